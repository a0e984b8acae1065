//! The whole tuning of §6.5 (issue 12's goal: ≤ 1 s): the nine parameters
//! of Table 6.1 from the estimated column to Table 6.2's four measured
//! locked frequencies, with the bent-arm checks of Tables 5.4-5.5, as
//! `flexarm tune` runs it. No peer: the thesis ran it in MATRIXx.

use flexarm_ident::tune::file::{THESIS_SECTION_6_5, TuneFile};
use flexarm_ident::tune::lm::LmOptions;
use flexarm_ident::tune::tune;
use flexarm_model::robots;

fn main() {
    divan::main();
}

#[divan::bench]
fn thesis_section_6_5(bencher: divan::Bencher) {
    let file = TuneFile::from_toml_str("thesis-6.5", THESIS_SECTION_6_5).unwrap();
    let text = robots::embedded_text("thesis-estimated").unwrap();
    bencher.bench(|| tune("thesis-estimated", text, &file, LmOptions::default(), &mut |_| {}).unwrap());
}
