//! flexarm-ident: from measurements to a model (Chapter 5). Signal
//! processing for modal testing — windows ([`window`]), Welch-averaged auto
//! and cross spectra ([`spectra`]) and the frequency response function with
//! its coherence ([`frf`]), with the analyser settings of §5.1.2 as a preset
//! — and the modal parameters ([`modal`]: from FRFs the thesis' peak
//! amplitude and circle fit and LSCF with LSFD shapes, from the responses
//! alone SSI-cov; the stabilisation diagram, the MAC, a virtual modal test
//! of a known model), the test geometry ([`geometry`]: where each response
//! was measured, for mode-shape displays) — and the model tuning of §6.5
//! ([`tune`]: a robot file's numbers fitted to measured natural frequencies).
//!
//! Conventions (SciPy's `welch`/`csd`/`coherence`, against which the
//! estimates are tested): one-sided spectral densities in unit²/Hz, the
//! cross spectrum G_xy = E[X* Y] of input x and response y, so that the FRF
//! H = Y/X is G_xy/G_xx (H1). Frequencies in Hz from 0 to the Nyquist
//! frequency in steps of fs/N for segments of N samples.

pub mod data;
pub mod frf;
pub mod geometry;
pub mod modal;
pub mod spectra;
pub mod tune;
pub mod uff;
pub mod window;

pub use realfft::num_complex::Complex64;
