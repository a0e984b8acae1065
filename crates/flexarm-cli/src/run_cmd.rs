//! `flexarm run`: a controller driving an arm through the runtime
//! (docs/runtime.md): the fixed-rate loop with the safety chain and the
//! sensor monitor, on the in-process simulated arm (`--backend sim`), a
//! plant in another process (`--backend remote`, `flexarm plant`) or a
//! recorded run (`--backend replay`). It records frames.csv, events.jsonl
//! (state changes and faults), hardware.json, outcome.json and timing.csv
//! (the wake-up and compute histograms) and, on the in-process arm, what
//! `simulate` writes of the true arm (run.csv, the plots, the measures);
//! it prints the timing and the faults,
//! and exits non-zero naming the fault when the safety chain trips (the
//! record complete). Ctrl-C presses the E-stop; a second Ctrl-C aborts.

use crate::output::{measures_table, write_run_csv};
use crate::run_folder::RunFolder;
use crate::{experiment_arg, interrupt, motion_arg, plots, robot_arg};
use anyhow::{Context, bail};
use flexarm_control::controllers::ControllerChoice;
use flexarm_control::shaping::command::{ShapedCommand, Shaping};
use flexarm_model::motion::Reference;
use flexarm_rt::hardware::ArmHardware;
use flexarm_rt::io::Converter;
use flexarm_rt::remote::{PlantSettings, RemoteConfig, RemoteHardware};
use flexarm_rt::replay::ReplayHardware;
use flexarm_rt::runtime::{Controllers, Ending, Event, LoopOutcome, LoopSettings, Pacing};
use flexarm_rt::session::{Scheduling, run_recorded};
use flexarm_rt::sim_hardware::{ScheduledFault, SensorFaultInjection, SimulatedBoards, SimulatedHardware};
use flexarm_rt::timing::Histogram;
use flexarm_study::experiments::{self, StandardTest};
use flexarm_study::in_process::simulated_hardware;
use std::io::Write as _;
use std::net::SocketAddr;
use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::AtomicBool;

#[derive(Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
enum Backend {
    /// The simulated arm in this process (simulated clock unless --clock wall).
    Sim,
    /// A plant in another process over the remote plant protocol (`flexarm plant`), on the wall clock.
    Remote,
    /// A recorded run (`--replay DIR`) played back, the writes checked against it.
    Replay,
}

#[derive(Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
enum TestArg {
    /// §11.3.1: 40° fifth-order steps in 1 s, ending elbow up.
    Tracking,
    /// §11.3.2: an impulse at the tip at the regulated end posture (in-process arm only).
    Disturbance,
}

#[derive(Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
enum Clock {
    /// The backend's clock: as fast as the machine allows, reproducible bit for bit.
    Simulated,
    /// The wall clock at absolute deadlines.
    Wall,
}

#[derive(clap::Args)]
pub struct Args {
    /// Embedded robot name or robot TOML file: the design model the controllers are designed on.
    #[arg(long, default_value = "thesis")]
    robot: String,
    /// The simulated arm for --backend sim when it is not the design model (an embedded robot or a robot file).
    #[arg(long)]
    plant: Option<String>,
    /// The controller (pd, pd-high, lqr, gs-lqr, mrac, inv-gs); the fallback is always pd.
    #[arg(long, default_value = "pd")]
    controller: String,
    /// A motion file (docs/motion-file.md) to follow instead of a standard test.
    #[arg(long, conflicts_with = "test")]
    motion: Option<PathBuf>,
    /// The standard test of §11.3 to run when no motion is given.
    #[arg(long, value_enum, default_value_t = TestArg::Tracking)]
    test: TestArg,
    /// Where the arm's I/O comes from.
    #[arg(long, value_enum, default_value_t = Backend::Sim)]
    backend: Backend,
    /// The plant's address for --backend remote (`flexarm plant` prints it).
    #[arg(long)]
    connect: Option<SocketAddr>,
    /// The recorded run to play back for --backend replay (a `flexarm run` output folder).
    #[arg(long)]
    replay: Option<PathBuf>,
    /// The loop's rate (Hz); default the controller's own. Another rate runs
    /// the controller's code faster or slower than designed (its discrete
    /// gains and filters keep their design period), as Table 11.1's
    /// "maximum allowable sampling rate" was found.
    #[arg(long, allow_negative_numbers = true)]
    rate: Option<f64>,
    /// The clock; default simulated for sim and replay, wall for remote.
    #[arg(long, value_enum)]
    clock: Option<Clock>,
    /// Ask for real-time priority (SCHED_FIFO) and pin the loop to one core; refused, it runs on with a warning.
    #[arg(long)]
    rt: bool,
    /// The core to pin the loop to with --rt (default the last).
    #[arg(long, requires = "rt")]
    cpu: Option<usize>,
    /// How long the reference runs (s); default the manoeuvre or motion plus 5 s.
    #[arg(long, allow_negative_numbers = true)]
    duration: Option<f64>,
    /// Move the arm from where it is to the reference's start first, at this speed (rad/s).
    #[arg(long, allow_negative_numbers = true)]
    homing_speed: Option<f64>,
    /// A fault the simulated boards develop, KIND:INDEX@SECONDS (sim backend):
    /// accelerometer-dead|stuck|saturated|nan|noisy:CHANNEL, encoder-jump|cable:JOINT (from 0). Repeatable.
    #[arg(long)]
    fault: Vec<String>,
    /// Consecutive cycles over their period that stop the arm (wall clock).
    #[arg(long, default_value_t = 3)]
    max_overruns: u32,
    /// Log a sensor fault but keep the controller (as the thesis' arm did, §12.2.4).
    #[arg(long)]
    no_fallback: bool,
    /// Ideal A/D and D/A (no quantisation), as the Chapter 11 simulations; default 12-bit boards (App. C.1).
    #[arg(long)]
    ideal_converters: bool,
    /// The accelerometer A/D's range (± g) with 12-bit boards.
    #[arg(long, default_value_t = 5.0, allow_negative_numbers = true)]
    adc_range_g: f64,
    /// Controller and sensor settings over the thesis' (see `flexarm experiment`).
    #[arg(long)]
    experiment: Option<PathBuf>,
    /// Output directory.
    #[arg(long, default_value = "out/run")]
    out: PathBuf,
}

/// Longest the reference may run (s).
const MAX_DURATION_S: f64 = 24.0 * 3600.0;

pub fn run(args: &Args) -> anyhow::Result<()> {
    let choice = ControllerChoice::from_key(&args.controller).with_context(|| {
        let known: Vec<_> = ControllerChoice::ALL.iter().map(|c| c.key()).collect();
        format!(
            "--controller: unknown controller {:?} (known: {})",
            args.controller,
            known.join(", ")
        )
    })?;
    let robot = robot_arg::load_design(&args.robot)?;
    let settings = experiment_arg::load(args.experiment.as_ref())?;
    let designs = robot.designs(settings.controllers);
    let main = choice.build(&designs)?;
    let test = match args.test {
        TestArg::Tracking => StandardTest::Tracking,
        TestArg::Disturbance => StandardTest::Disturbance,
    };
    if test == StandardTest::Disturbance && args.backend != Backend::Sim {
        bail!(
            "--test disturbance: the impulse at the tip is given to the in-process simulated arm (--backend sim)"
        );
    }
    let reference = match &args.motion {
        Some(path) => Reference::Motion(motion_arg::load(path, &robot)?),
        None => experiments::reference(test, designs.arm().dims().joints).into(),
    };
    let design_rate_hz = 1.0 / main.sample_period_s();
    let rate_hz = args.rate.unwrap_or(design_rate_hz);
    if !(flexarm_rt::runtime::MIN_RATE_HZ..=flexarm_rt::runtime::MAX_RATE_HZ).contains(&rate_hz) {
        bail!(
            "--rate {rate_hz}: the loop runs at {} to {} Hz",
            flexarm_rt::runtime::MIN_RATE_HZ,
            flexarm_rt::runtime::MAX_RATE_HZ
        );
    }
    if (rate_hz - design_rate_hz).abs() > 1e-9 * design_rate_hz {
        eprintln!(
            "warning: {} was designed for {design_rate_hz} Hz; it runs at {rate_hz} Hz with its design-period gains and filters",
            choice.key()
        );
    }
    let duration_s = args.duration.unwrap_or(match &reference {
        _ if test == StandardTest::Disturbance && args.motion.is_none() => {
            experiments::DISTURBANCE_TIME_S + experiments::DISTURBANCE_WINDOW_S
        }
        Reference::Motion(plan) => plan.manoeuvre_end_s() + 5.0,
        Reference::Trajectory(t) => t.end_time_s() + 5.0,
    });
    if !(duration_s > 0.0 && duration_s <= MAX_DURATION_S) {
        bail!("--duration {duration_s}: it must be in (0, {MAX_DURATION_S}] s");
    }
    if let Some(speed) = args.homing_speed {
        let top = flexarm_rt::safety::SafetyLimits::default().max_speed_rad_s;
        if !(speed > 0.0 && speed <= top) {
            bail!(
                "--homing-speed {speed}: the homing speed must be in (0, {top:.3}] rad/s (the joints' limit)"
            );
        }
    }
    let period_s = 1.0 / rate_hz;
    if duration_s < 10.0 * period_s {
        bail!("--duration {duration_s}: under ten of the loop's periods ({period_s} s)");
    }
    // The fallback PD at the loop's period (its derivative filter is discrete).
    let mut controllers = Controllers {
        main,
        fallback: ControllerChoice::fallback_pd(&designs, period_s)?,
    };
    let accelerometers = choice.uses_accelerometers().then_some(settings.accelerometers);
    let (adc, dac) = match args.ideal_converters {
        true => (Converter::Ideal, Converter::Ideal),
        false => {
            if !(args.adc_range_g > 0.0 && args.adc_range_g <= 1000.0) {
                bail!("--adc-range-g {}: it must be in (0, 1000] g", args.adc_range_g);
            }
            (
                Converter::twelve_bit(args.adc_range_g * 9.80665),
                Converter::twelve_bit(10.0),
            )
        }
    };
    let faults = args
        .fault
        .iter()
        .map(|f| parse_fault(f))
        .collect::<anyhow::Result<Vec<_>>>()?;
    if !faults.is_empty() && args.backend != Backend::Sim {
        bail!("--fault: faults are injected into the in-process simulated arm (--backend sim)");
    }
    for (fault, text) in faults.iter().zip(&args.fault) {
        if fault.at_time_s >= duration_s {
            eprintln!(
                "warning: --fault {text}: it would begin after the run's {duration_s} s and never happen"
            );
        }
    }
    // The in-process arm also records the truth (as a simulation does) for
    // run.csv, the plots and the measures, when the run starts at the
    // reference (no homing) and fits the simulator's bounds.
    let log_every = ((1e-3 / period_s).round() as u64).max(1);
    let cycles = (duration_s / period_s).round();
    let truth_fits = args.homing_speed.is_none()
        && cycles / log_every as f64 <= flexarm_model::bounds::MAX_LOG_ROWS
        && cycles * 10.0 <= flexarm_model::bounds::MAX_SIGNAL_SAMPLES;
    let mut arm: Arm = match args.backend {
        Backend::Sim => {
            let plant_arm =
                robot_arg::load_plant(args.plant.as_deref())?.unwrap_or_else(|| Arc::clone(designs.arm()));
            let boards = SimulatedBoards {
                accelerometer_adc: adc,
                dac,
                faults,
                ..SimulatedBoards::default()
            };
            let test = args.motion.is_none().then_some(test);
            let simulated =
                simulated_hardware(plant_arm, &reference, test, accelerometers, period_s, boards)?;
            Arm::Sim(Box::new(match truth_fits {
                true => simulated.with_truth(log_every, cycles as usize),
                false => simulated,
            }))
        }
        Backend::Remote => {
            let address = args
                .connect
                .context("--backend remote needs --connect ADDRESS (what `flexarm plant` printed)")?;
            let plant_settings = PlantSettings {
                period_s,
                accelerometers,
                accelerometer_adc: adc,
                dac,
                initial_angles_rad: reference.initial_angles_rad().to_vec(),
            };
            Arm::Remote(
                RemoteHardware::connect(address, &plant_settings, RemoteConfig::default())
                    .with_context(|| format!("connecting to the plant at {address}"))?,
            )
        }
        Backend::Replay => {
            let dir = args
                .replay
                .as_ref()
                .context("--backend replay needs --replay DIR (a `flexarm run` folder)")?;
            let replay = ReplayHardware::open(dir)?;
            if !replay.complete() {
                eprintln!(
                    "warning: {} ends without its end line (the run was cut short): {} cycles replay",
                    dir.display(),
                    replay.len()
                );
            }
            Arm::Replay(replay)
        }
    };
    let clock = args.clock.unwrap_or(match args.backend {
        Backend::Remote => Clock::Wall,
        Backend::Sim | Backend::Replay => Clock::Simulated,
    });
    let loop_settings = LoopSettings {
        pacing: match clock {
            Clock::Simulated => Pacing::Simulated,
            Clock::Wall => Pacing::WallClock,
        },
        duration_s,
        band_hz: settings.accelerometers.band_hz,
        homing_speed_rad_s: args.homing_speed,
        fallback_on_sensor_fault: !args.no_fallback,
        max_consecutive_overruns: args.max_overruns.max(1),
        ..LoopSettings::default()
    };

    let folder = RunFolder::begin(&args.out, "run")?;
    let stop = Arc::new(AtomicBool::new(false));
    interrupt::first_signal_sets(Arc::clone(&stop))?;
    eprintln!(
        "{} on {} at {rate_hz} Hz ({} clock), recording into {} (Ctrl-C: E-stop)",
        choice.key(),
        arm.hardware().info().name,
        match clock {
            Clock::Simulated => "simulated",
            Clock::Wall => "wall",
        },
        folder.dir().display()
    );
    let total = (duration_s * rate_hz).round().max(1.0);
    let mut next_report = 0.1;
    let mut references = Vec::new();
    let session = run_recorded(
        arm.hardware(),
        &mut controllers,
        &reference,
        &Default::default(),
        &loop_settings,
        Scheduling {
            realtime: args.rt,
            cpu: args.cpu,
        },
        folder.dir(),
        &stop,
        &mut |event| print_event(event),
        &mut |frame| {
            if truth_fits && frame.cycle.is_multiple_of(log_every) {
                references.push(frame.reference_rad[..frame.joints].to_vec());
            }
            let done = frame.cycle as f64 / total;
            if done >= next_report {
                eprint!("\r{:>3.0} % ", 100.0 * done);
                next_report += 0.1;
            }
        },
    )?;
    eprintln!();
    if let Some(promotion) = &session.promotion {
        if let Err(why) = &promotion.realtime {
            eprintln!("warning: no real-time priority: {why}");
        }
        if let Err(why) = &promotion.pinned_to {
            eprintln!("warning: not pinned: {why}");
        }
    }
    let outcome = session.outcome;
    write_timing(folder.dir(), &outcome)?;
    let mut written = vec![
        "frames.csv",
        "events.jsonl",
        "hardware.json",
        "outcome.json",
        "timing.csv",
    ];
    if let Arm::Sim(simulated) = &mut arm {
        let mut command = ShapedCommand::new(&reference, &Shaping::None)?;
        let name = choice.key().to_string();
        if let Some(log) = flexarm_rt::simulation::truth_log(simulated, &mut command, references, name) {
            let end_s = match &reference {
                Reference::Motion(plan) => plan.manoeuvre_end_s(),
                Reference::Trajectory(t) => t.end_time_s(),
            };
            let measures = match (test, &args.motion) {
                (StandardTest::Disturbance, None) => flexarm_study::metrics::disturbance_measures(
                    &log.signals,
                    experiments::DISTURBANCE_TIME_S,
                    experiments::DISTURBANCE_WINDOW_S,
                )
                .named(),
                _ => flexarm_study::metrics::tracking_measures(&log.signals, end_s).named(),
            };
            let title = format!(
                "{} on the simulated {}: the true arm",
                choice.key(),
                designs.arm().name()
            );
            outln!("{}", measures_table(&title, &measures, None));
            write_run_csv(&log, &folder.dir().join("run.csv"))?;
            plots::write_run_plots(&log, folder.dir(), &title)?;
            written.extend(["run.csv", "joints.svg", "deflections.svg", "voltages.svg"]);
        }
    }
    folder.commit()?;
    outln!("{}", outcome_text(&outcome, rate_hz));
    outln!("wrote {} in {}", written.join(", "), args.out.display());
    if outcome.ending == Ending::Tripped {
        let cause = outcome
            .faults
            .iter()
            .rev()
            .find(|f| !f.cause.encoders_still_good())
            .map_or("unknown".to_string(), |f| {
                format!("{} at {:.4} s", f.cause.describe(), f.time_s)
            });
        let detail = outcome
            .hardware_error
            .as_deref()
            .map_or(String::new(), |e| format!(" ({e})"));
        bail!(
            "the safety chain stopped the arm: {cause}{detail}; the record is complete in {}",
            args.out.display()
        );
    }
    Ok(())
}

/// The backend, kept by kind: the in-process arm's truth is read after the run.
enum Arm {
    Sim(Box<SimulatedHardware>),
    Remote(RemoteHardware),
    Replay(ReplayHardware),
}

impl Arm {
    fn hardware(&mut self) -> &mut (dyn ArmHardware + Send) {
        match self {
            Arm::Sim(h) => h.as_mut(),
            Arm::Remote(h) => h,
            Arm::Replay(h) => h,
        }
    }
}

/// `accelerometer-dead:3@1.2` → channel 3 dead from 1.2 s.
fn parse_fault(text: &str) -> anyhow::Result<ScheduledFault> {
    let usage = "expected KIND:INDEX@SECONDS, e.g. accelerometer-dead:3@1.2";
    let (what, time) = text
        .split_once('@')
        .with_context(|| format!("--fault {text:?}: {usage}"))?;
    let (kind, index) = what
        .split_once(':')
        .with_context(|| format!("--fault {text:?}: {usage}"))?;
    let index: usize = index
        .parse()
        .with_context(|| format!("--fault {text:?}: {index:?} is not an index"))?;
    let at_time_s: f64 = time
        .parse()
        .ok()
        .filter(|t: &f64| t.is_finite() && *t >= 0.0)
        .with_context(|| format!("--fault {text:?}: {time:?} is not a time in seconds"))?;
    let fault = match kind {
        "accelerometer-dead" => SensorFaultInjection::AccelerometerDead { channel: index },
        "accelerometer-stuck" => SensorFaultInjection::AccelerometerStuck { channel: index },
        "accelerometer-saturated" => SensorFaultInjection::AccelerometerSaturated { channel: index },
        "accelerometer-nan" => SensorFaultInjection::AccelerometerNan { channel: index },
        "accelerometer-noisy" => SensorFaultInjection::AccelerometerNoisy {
            channel: index,
            std_m_s2: 5.0,
        },
        "encoder-jump" => SensorFaultInjection::EncoderJump {
            joint: index,
            counts: 10_000.0,
        },
        "encoder-cable" => SensorFaultInjection::EncoderCable { joint: index },
        other => bail!(
            "--fault {text:?}: unknown kind {other:?} (accelerometer-dead, accelerometer-stuck, accelerometer-saturated, \
             accelerometer-nan, accelerometer-noisy, encoder-jump, encoder-cable)"
        ),
    };
    Ok(ScheduledFault { at_time_s, fault })
}

fn print_event(event: &Event) {
    match event {
        Event::Fault { fault, fell_back } => eprintln!(
            "\nfault at {:.4} s (cycle {}): {}{}",
            fault.time_s,
            fault.cycle,
            fault.cause.describe(),
            if *fell_back {
                "; fell back to PD with gravity and friction compensation (latched until reset)"
            } else {
                ""
            }
        ),
        Event::ResumeRefused {
            time_s,
            joint,
            offset_rad,
            ..
        } => eprintln!(
            "\nresume refused at {time_s:.4} s: joint {} is {:.4}° from where tele-operation began",
            joint + 1,
            offset_rad.to_degrees()
        ),
        Event::State { .. } | Event::FallbackReset { .. } => {}
    }
}

/// The run's ending, faults and timing, for the console.
fn outcome_text(outcome: &LoopOutcome, rate_hz: f64) -> String {
    let mut t = format!(
        "{:?} after {} cycles in state {}; {} deadline misses, {} frames lost{}",
        outcome.ending,
        outcome.cycles,
        outcome.final_state.key(),
        outcome.deadline_misses,
        outcome.frames_lost,
        outcome
            .fallback_from_cycle
            .map_or(String::new(), |k| format!("; on the fallback from cycle {k}")),
    );
    t += "\n            count      p50 µs      p99 µs    p99.9 µs      max µs";
    for (name, summary) in [("wake late", outcome.wake_late), ("compute", outcome.compute)] {
        match summary {
            Some(s) => {
                t += &format!(
                    "\n{name:<10} {:>8} {:>11.2} {:>11.2} {:>11.2} {:>11.2}",
                    s.count, s.p50_us, s.p99_us, s.p999_us, s.max_us
                )
            }
            None => t += &format!("\n{name:<10} n/a (not timed on the simulated clock)"),
        }
    }
    if let Some(c) = outcome.compute {
        t += &format!(
            "\nsustainable rate from the compute p99.9: {:.0} Hz (the loop ran at {rate_hz} Hz)",
            1e6 / c.p999_us.max(1e-3)
        );
    }
    t
}

/// timing.csv: the wake-up and compute histograms' non-empty buckets.
fn write_timing(dir: &std::path::Path, outcome: &LoopOutcome) -> anyhow::Result<()> {
    let path = dir.join("timing.csv");
    let mut text = String::from("histogram,upper_bound_ns,count\n");
    let mut rows = |name: &str, h: &Histogram| {
        for (ns, count) in h.buckets() {
            text += &format!("{name},{ns},{count}\n");
        }
    };
    rows("wake_late", &outcome.wake_late_histogram);
    rows("compute", &outcome.compute_histogram);
    std::fs::File::create(&path)
        .and_then(|mut f| f.write_all(text.as_bytes()))
        .with_context(|| format!("writing {}", path.display()))
}
