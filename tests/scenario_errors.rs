//! Bad scenarios: every one gets a short message with file:line:col or a field path, a
//! non-zero exit, and no replay on disk.

use std::path::PathBuf;
use std::process::Command;

fn demo() -> String {
    std::fs::read_to_string(PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("scenarios/demo.ron")).unwrap()
}

/// Writes `text` as a scenario, runs it, and returns (exit code, stderr, replay exists).
fn run_text(name: &str, text: &str) -> (Option<i32>, String, bool) {
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("sortie-errors-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let scenario = dir.join(format!("{name}.ron"));
    let out = dir.join(format!("{name}.mcap"));
    std::fs::write(&scenario, text).unwrap();
    let o =
        Command::new(env!("CARGO_BIN_EXE_sortie")).arg("run").arg(&scenario).arg("--out").arg(&out).output().unwrap();
    (o.status.code(), String::from_utf8_lossy(&o.stderr).into_owned(), out.exists())
}

fn assert_rejected(name: &str, text: String, expect: &[&str]) {
    assert_ne!(text, demo(), "{name}: the edit did not apply");
    let (code, stderr, wrote) = run_text(name, &text);
    assert_eq!(code, Some(2), "{name}: exit code; stderr:\n{stderr}");
    assert!(!wrote, "{name}: no replay may be written");
    for e in expect {
        assert!(stderr.contains(e), "{name}: expected {e:?} in:\n{stderr}");
    }
    assert!(stderr.lines().count() <= 24, "{name}: keep it to one screen:\n{stderr}");
}

#[test]
fn syntax_error_names_line_and_column() {
    assert_rejected(
        "syntax",
        demo().replace("radius: 45),", "radius: 45)"),
        &["syntax.ron:13:9", "Expected comma", "^"],
    );
}

#[test]
fn unknown_field_names_line_column_and_the_expected_fields() {
    let text = demo().replace("beams: 31", "beams: 31, colour: 3");
    assert_rejected("unknown", text, &["unknown.ron:22:", "colour", "`range`, `fov`, or `beams`"]);
}

#[test]
fn negative_radius_names_the_field_path() {
    assert_rejected(
        "negative",
        demo().replace("radius: 45", "radius: -45"),
        &["obstacles[0].radius", "expected a number > 0"],
    );
}

#[test]
fn start_inside_an_obstacle_is_rejected() {
    // Exactly at the circle's centre: the case where parry's projection is NaN.
    let text = demo().replace("start: (x: 50, y: 100, heading: 0.0)", "start: (x: 500, y: 190, heading: 0.0)");
    assert_rejected("inside", text, &["uavs[0].start", "inside obstacles[0]"]);
}

#[test]
fn nan_and_infinity_are_rejected_by_validation() {
    assert_rejected(
        "nan",
        demo().replace("cruise_speed: 28", "cruise_speed: NaN"),
        &["uavs[2].planner.Direct.cruise_speed", "finite"],
    );
    assert_rejected("inf", demo().replace("range: 120", "range: inf"), &["uavs[1].sensors[0].range", "finite"]);
}

#[test]
fn limits_must_be_ordered_and_ids_unique() {
    let text = demo().replace("id: 3,", "id: 2,\n            limits: (speed_min: 50, speed_max: 20),");
    assert_rejected("limits", text, &["uavs[2].id", "used twice", "uavs[2].limits", "speed_min ≤ speed_max"]);
}

#[test]
fn a_missing_file_is_a_clear_error() {
    let o = Command::new(env!("CARGO_BIN_EXE_sortie")).args(["run", "no/such/file.ron"]).output().unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("no/such/file.ron: cannot read scenario"));
}

#[test]
fn field_dstar_needs_a_radar_and_one_byte_ids() {
    let text = demo()
        .replacen("planner: Direct(cruise_speed: 20),", "planner: FieldDStar(obstacle_cost: 1),", 1)
        .replacen("id: 1,", "id: 300,", 1);
    // UAV 300 keeps its radar; make UAV 2 (range disc only) a field_dstar UAV too.
    let text = text.replacen("planner: Direct(cruise_speed: 20),", "planner: FieldDStar(),", 1);
    assert_rejected(
        "field_dstar",
        text,
        &[
            "uavs[0].id: expected an id from 0 to 254",
            "uavs[0].planner.FieldDStar.obstacle_cost: expected at least 2",
            "uavs[1].sensors: expected a Radar sensor",
        ],
    );
}

/// Issue 37, part 6: a `FieldDStar` UAV that writes no `limits` takes paper 004's UAV (Table
/// 6's would be refused: its tracker needs turn_accel_max ≥ 2.4), and it flies; a field it
/// does write is its own, the rest still the planner's (here too slow a turn: refused, naming
/// the field).
#[test]
fn a_planner_declares_the_limits_its_uavs_default_to() {
    let minimal = r#"(name: "minimal", world: (min: (0, 0), max: (200, 200)),
        uavs: [(id: 1, start: (x: 10, y: 10), goal: (x: 190, y: 190),
                sensors: [Radar(range: 40, fov: 1.6, beams: 33)], planner: FieldDStar())])"#;
    let (code, stderr, wrote) = run_text("field_dstar_minimal", minimal);
    assert_eq!(code, Some(0), "{stderr}");
    assert!(wrote, "it flies");
    let src = sortie_systems::Source::from_text("minimal", minimal).unwrap();
    let limits = src.scenario.uavs[0].limits;
    assert_eq!((limits.speed_max, limits.turn_rate_max, limits.turn_accel_max), (12.0, 1.2, 3.0), "paper 004's UAV");
    let partial = minimal.replacen("sensors:", "limits: (turn_accel_max: 0.5), sensors:", 1);
    let (code, stderr, wrote) = run_text("field_dstar_partial", &partial);
    assert_eq!(code, Some(2), "{stderr}");
    assert!(!wrote);
    assert!(
        stderr.contains("uavs[0].limits.turn_accel_max: expected at least heading_gain × turn_rate_max = 2 × 1.2"),
        "{stderr}"
    );
    // Other planners keep Table 6's.
    let direct = minimal.replacen("planner: FieldDStar()", "planner: Direct()", 1);
    let limits = sortie_systems::Source::from_text("direct", &direct).unwrap().scenario.uavs[0].limits;
    assert_eq!(limits, sortie_engine::scenario::LimitsSpec::TABLE_6);
}
