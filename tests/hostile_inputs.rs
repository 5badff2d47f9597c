//! No input can crash, hang or exhaust sortie. The corpus under `tests/hostile/` holds every
//! reproducer found so far: scenarios that used to panic, abort or hang a run (each names, in
//! its first line, what the refusal must say), and corrupted replays that used to panic or
//! abort the reader. Each must give exit 2 with a message naming the field or byte, and write
//! nothing. Generated cases (too large to keep as files) are built here.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

mod common;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn tmp(name: &str) -> PathBuf {
    let d =
        std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("sortie-hostile-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn sortie(args: &[&std::ffi::OsStr]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_sortie")).args(args).output().expect("sortie runs")
}

fn os(s: &str) -> &std::ffi::OsStr {
    std::ffi::OsStr::new(s)
}

fn files(dir: &str, ext: &str) -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(root().join(dir))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == ext))
        .collect();
    v.sort();
    assert!(!v.is_empty(), "{dir} holds no .{ext} file");
    v
}

/// The refusal a corpus scenario expects, from its first line `// expect: …`.
fn expectation(path: &Path) -> String {
    let bytes = std::fs::read(path).unwrap();
    let first = bytes.split(|&b| b == b'\n').next().unwrap();
    String::from_utf8_lossy(first).strip_prefix("// expect: ").expect("first line is `// expect: …`").to_owned()
}

fn assert_refused(o: &Output, want: &str, what: &str) {
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{what}: expected exit 2, stderr:\n{err}");
    assert!(err.contains(want), "{what}: expected the message to contain\n  {want}\nstderr:\n{err}");
    assert!(!err.contains("panicked"), "{what}: a panic reached the user:\n{err}");
}

#[test]
fn hostile_scenarios_are_refused_by_check_and_run_before_any_work() {
    let out = tmp("scenarios");
    for path in files("tests/hostile/scenarios", "ron") {
        let want = expectation(&path);
        let name = path.file_name().unwrap().to_string_lossy().into_owned();
        assert_refused(&sortie(&[os("check"), path.as_os_str()]), &want, &format!("check {name}"));
        let replay = out.join(format!("{name}.mcap"));
        let o = sortie(&[os("run"), path.as_os_str(), os("--out"), replay.as_os_str()]);
        assert_refused(&o, &want, &format!("run {name}"));
        assert!(!replay.exists(), "run {name}: a refused scenario wrote a replay");
    }
}

/// Cases too large to keep as files: 200 000 obstacles (the limit is 100 000), a UAV with
/// 1 000 radars of 4 096 beams, a scenario file over the size limit.
#[test]
fn generated_hostile_scenarios_are_refused() {
    let dir = tmp("generated");
    let uav = "(id: 0, start: (x: 1, y: 1), goal: (x: 999999, y: 999999), planner: Direct())";
    let circles: Vec<String> = (0..200_000)
        .map(|i| format!("Circle(center: ({}, {}), radius: 1)", 10 + i % 1000 * 900, 10 + i / 1000 * 900))
        .collect();
    let many = format!(
        "(name: \"many\", world: (min: (0, 0), max: (1000000, 1000000)), obstacles: [{}], uavs: [{uav}])",
        circles.join(", ")
    );
    let radars = vec!["Radar(range: 50, fov: 1, beams: 4096)"; 1000].join(", ");
    let beams = format!(
        "(name: \"beams\", world: (min: (0, 0), max: (1000000, 1000000)), uavs: [(id: 0, start: (x: 1, y: 1), goal: (x: 9, y: 9), sensors: [{radars}], planner: Direct())])"
    );
    let padding =
        format!("(name: \"big\", world: (min: (0, 0), max: (10, 10)), uavs: [{uav}])\n{}", "//\n".repeat(9 << 20));
    for (name, text, want) in [
        ("many_obstacles", many, "obstacles: needs 200000 obstacles"),
        ("thousand_radars", beams, "uavs[0].sensors: needs 1000 sensors"),
        ("oversized_file", padding, "more than the limit of 16777216"),
    ] {
        let path = dir.join(format!("{name}.ron"));
        std::fs::write(&path, text).unwrap();
        assert_refused(&sortie(&[os("check"), path.as_os_str()]), want, name);
    }
}

#[test]
fn allow_large_raises_the_limits_on_purpose() {
    let path = root().join("tests/hostile/scenarios/field_dstar_world_1e5.ron");
    let o = sortie(&[os("check"), path.as_os_str(), os("--allow-large")]);
    assert!(o.status.success(), "400 M cells is within the large limit: {}", String::from_utf8_lossy(&o.stderr));
}

#[test]
fn corrupted_replays_are_refused_by_info_verify_and_plot() {
    let out = tmp("replays");
    for path in files("tests/hostile/replays", "mcap") {
        let name = path.file_name().unwrap().to_string_lossy().into_owned();
        for command in ["info", "verify"] {
            let o = sortie(&[os(command), path.as_os_str()]);
            assert_refused(&o, "is not a readable sortie replay", &format!("{command} {name}"));
        }
        let svg = out.join(format!("{name}.svg"));
        let o = sortie(&[os("plot"), path.as_os_str(), os("--out"), svg.as_os_str()]);
        assert_refused(&o, "is not a readable sortie replay", &format!("plot {name}"));
        assert!(!svg.exists(), "plot {name}: wrote a figure of a corrupt replay");
    }
}

/// A replay another build wrote in replay format 3 (the golden `crash_wall` before format 4):
/// `verify` and `plot` refuse it with the reason and what to do, before any work; `info`
/// still reads it.
#[test]
fn another_replay_format_is_refused_by_verify_and_plot_with_the_reason() {
    let path = root().join("tests/hostile/old_format/crash_wall_format3.mcap");
    let why = "replay format 3, this sortie reads format 5: re-record it";
    assert_refused(&sortie(&[os("verify"), path.as_os_str()]), why, "verify format 3");
    let svg = tmp("old-format").join("old.svg");
    assert_refused(&sortie(&[os("plot"), path.as_os_str(), os("--out"), svg.as_os_str()]), why, "plot format 3");
    assert!(!svg.exists(), "plot drew a replay it cannot read");
    let o = sortie(&[os("info"), path.as_os_str()]);
    assert!(o.status.success(), "info of a format-3 replay: {}", String::from_utf8_lossy(&o.stderr));
}

/// A well-formed replay whose embedded scenario would run for ever: `verify` validates it
/// with the same limits before re-simulating.
#[test]
fn verify_refuses_an_embedded_scenario_past_the_limits() {
    use sortie_engine::replay::{ReplayWriter, RunInfo};
    let text = std::fs::read_to_string(root().join("tests/hostile/scenarios/dt_1ns_1e12_ticks.ron")).unwrap();
    let info = RunInfo {
        scenario_name: "h".into(),
        scenario_text: text,
        seed: 0,
        dt_ns: 1,
        channels: vec![],
        layout: sortie_engine::replay::ReplayLayout::PerUav,
    };
    let bytes = ReplayWriter::new(&info).unwrap().finish("complete", 0).unwrap();
    let path = tmp("crafted").join("endless.mcap");
    std::fs::write(&path, bytes).unwrap();
    assert_refused(&sortie(&[os("verify"), path.as_os_str()]), "end.max_ticks: needs 1e12 ticks", "verify endless");
}

/// Well-formed replays of this format whose binary `/sortie/state` lies: bytes that are not
/// protobuf, and a state with a NaN position (protobuf carries NaN where JSON could not).
/// `plot` refuses both, naming the channel, and draws nothing.
#[test]
fn plot_refuses_state_messages_that_do_not_decode_or_are_not_finite() {
    use prost::Message as _;
    use sortie_engine::replay::Topic;
    use sortie_engine::replay::messages::{UavState, UavStates};
    let text = std::fs::read_to_string(root().join("scenarios/demo.ron")).unwrap();
    let nan = UavStates { tick: 1, uavs: vec![UavState { id: 0, x: f64::NAN, ..Default::default() }] }.encode_to_vec();
    let cases = [("garbage", vec![0xff; 40], "failed to decode"), ("nan", nan, "non-finite position")];
    plot_refuses_each(&text, Topic::State, &cases, "state");
}

/// The fleet layout's `/sortie/fleet` lies the same ways, and one more: columns of different
/// lengths (a valid protobuf message that no writer of this format produces).
#[test]
fn plot_refuses_fleet_columns_that_are_ragged_or_not_finite() {
    use prost::Message as _;
    use sortie_engine::replay::Topic;
    use sortie_engine::replay::messages::FleetState;
    let text = std::fs::read_to_string(root().join("scenarios/demo.ron")).unwrap();
    let column = |v: f64| vec![v];
    let fleet = |x: Vec<f64>| FleetState {
        tick: 1,
        id: vec![0],
        x,
        y: column(0.0),
        heading: column(0.0),
        speed: column(0.0),
        turn_rate: column(0.0),
        status: vec![0],
    };
    let cases = [
        ("ragged", fleet(vec![1.0, 2.0]).encode_to_vec(), "its columns differ in length"),
        ("nan", fleet(column(f64::INFINITY)).encode_to_vec(), "non-finite position"),
        ("garbage", vec![0xff; 40], "failed to decode"),
    ];
    plot_refuses_each(&text, Topic::Fleet, &cases, "fleet_state");
}

/// Each case, `(name, message data, why)`, as the one message on `topic` of a replay of this
/// format embedding `scenario`: `plot` refuses it, naming the channel and why, and draws nothing.
fn plot_refuses_each(scenario: &str, topic: sortie_engine::replay::Topic, cases: &[(&str, Vec<u8>, &str)], dir: &str) {
    use sortie_engine::replay::{OutMessage, ReplayLayout, ReplayWriter, RunInfo, Topic};
    let layout = if topic == Topic::Fleet { ReplayLayout::Fleet } else { ReplayLayout::PerUav };
    let dir = tmp(dir);
    for (name, data, why) in cases {
        let info = RunInfo {
            scenario_name: "demo".into(),
            scenario_text: scenario.to_owned(),
            seed: 0,
            dt_ns: 1,
            channels: vec![],
            layout,
        };
        let mut w = ReplayWriter::new(&info).unwrap();
        w.write(&OutMessage::bytes(topic, 0, data.clone())).unwrap();
        let path = dir.join(format!("{name}.mcap"));
        std::fs::write(&path, w.finish("complete", 1).unwrap()).unwrap();
        let svg = dir.join(format!("{name}.svg"));
        let o = sortie(&[os("plot"), path.as_os_str(), os("--out"), svg.as_os_str()]);
        let said = format!("message on {} at 0 ns is not what sortie writes", topic.name());
        assert_refused(&o, &said, &format!("plot {name}"));
        assert!(
            String::from_utf8_lossy(&o.stderr).contains(why),
            "plot {name}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        assert!(!svg.exists(), "plot {name}: wrote a figure");
    }
}

#[test]
fn plot_refuses_a_tick_past_the_replay() {
    let golden = root().join("replays/crash_wall.mcap");
    let svg = tmp("plot").join("x.svg");
    let o = sortie(&[os("plot"), golden.as_os_str(), os("--out"), svg.as_os_str(), os("--at"), os("9999")]);
    assert_refused(&o, "--at 9999: the replay's last recorded tick is", "plot --at 9999");
    assert!(!svg.exists());
}

/// The class "a message prints a 300-digit number": every float field of every shipped
/// scenario (its defaults written out, so parameters a file omits are covered too), set in
/// turn to 1e300, -1e300 and 1e-300, is refused or accepted with messages whose numbers are
/// in exponent form: no run of 16 or more digits anywhere.
#[test]
fn absurd_numbers_in_any_field_print_in_exponent_form() {
    use sortie_systems::sim::Source;
    let config = ron::ser::PrettyConfig::default()
        .extensions(ron::extensions::Extensions::IMPLICIT_SOME | ron::extensions::Extensions::UNWRAP_VARIANT_NEWTYPES);
    // Every shipped scenario (not experiments): each planner's, without naming any.
    let picks: Vec<String> = common::shipped_scenarios(&root(), &["experiments"])
        .iter()
        .map(|p| p.strip_prefix(root().join("scenarios")).unwrap().display().to_string())
        .collect();
    assert!(picks.len() >= 10, "{picks:?}");
    let mut checked = 0;
    for pick in &picks {
        let pick = pick.as_str();
        let path = root().join("scenarios").join(pick);
        let source = Source::from_file(&path).unwrap();
        let text = ron::ser::to_string_pretty(&source.scenario, config.clone()).unwrap();
        // Float literals as the serialiser writes them: digits, a point, digits.
        let bytes = text.as_bytes();
        let mut spans = Vec::new();
        let mut i = 0;
        while i < bytes.len() {
            let starts =
                (bytes[i].is_ascii_digit() || bytes[i] == b'-') && (i == 0 || !bytes[i - 1].is_ascii_alphanumeric());
            if starts {
                let mut j = i + 1;
                while j < bytes.len()
                    && (bytes[j].is_ascii_digit() || bytes[j] == b'.' || bytes[j] == b'e' || bytes[j] == b'-')
                {
                    j += 1;
                }
                if text[i..j].contains('.') {
                    spans.push((i, j));
                }
                i = j;
            } else {
                i += 1;
            }
        }
        assert!(spans.len() > 10, "{pick}: float fields found: {}", spans.len());
        if let Err(e) = Source::from_text(pick, text.clone()) {
            panic!("{pick} written out with its defaults does not read back: {e}");
        }
        for &(a, b) in &spans {
            for value in ["1e300", "-1e300", "1e-300"] {
                let changed = format!("{}{value}{}", &text[..a], &text[b..]);
                checked += 1;
                let message = match Source::from_text(pick, changed) {
                    Ok(_) => continue,
                    Err(sortie_engine::scenario::ScenarioError::Invalid { issues, .. }) => {
                        issues.iter().map(ToString::to_string).collect::<Vec<_>>().join("\n")
                    }
                    Err(e) => e.to_string(),
                };
                // A run of 16+ digits is a number written out in full, unless it is the
                // mantissa of an exponent form (after a point, not a streak of zeros).
                let mut longest = 0;
                let mut rest = message.as_str();
                while let Some(k) = rest.find(|c: char| c.is_ascii_digit()) {
                    let after_point = rest[..k].ends_with('.');
                    let run = rest[k..].find(|c: char| !c.is_ascii_digit()).map_or(rest.len() - k, |n| n);
                    let digits = &rest[k..k + run];
                    if !after_point || digits.starts_with("000000") {
                        longest = longest.max(run);
                    }
                    rest = &rest[k + run..];
                }
                assert!(
                    longest < 16,
                    "{pick}: `{}` set to {value} gives a {longest}-digit number:\n{message}",
                    text[..a].lines().last().unwrap_or("").trim()
                );
                assert!(!message.contains("null"), "{pick}: {value}: {message}");
            }
        }
    }
    assert!(checked > 500, "{checked} cases");
}
