//! Invalid scenario sections are rejected with messages that name the field (docs/scenario.md).

use serde::Deserialize;
use train_model::{ModelError, Profile, ProfileParams, TrackParams, TrainModel, TrainParams};

/// The model-related sections of a scenario file.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct Sections {
    train: TrainParams,
    track: TrackParams,
    profile: ProfileParams,
    rho: Vec<f64>,
}

const PAPER: &str = r#"{
  "train": { "masses_kg": [95800, 95600, 95800], "davis_a": 2.031, "davis_b": 0.0622,
             "davis_c": 0.00187, "coupler_stiffness": 80000, "spacing_m": 46.6, "g": 9.8 },
  "track": { "curve_length_m": 1000, "curve_angle_rad": 2.0943951, "slope_rad": 0.0087266,
             "tunnel_length_m": 5000 },
  "profile": { "kind": "trapezoid", "distance_m": 2265.3, "duration_s": 150, "accel_mps2": 0.8 },
  "rho": [1, 0.8, 0.6]
}"#;

#[derive(Debug)]
enum Failure {
    Parse(String),
    Model(ModelError),
}

fn load(json: &str) -> Result<(TrainModel, Profile), Failure> {
    let s: Sections = serde_json::from_str(json).map_err(|e| Failure::Parse(e.to_string()))?;
    // The field path of rho in a scenario file is faults.rho.
    let model = TrainModel::new(&s.train, &s.track, &s.rho).map_err(Failure::Model)?;
    let profile = Profile::from_params(&s.profile).map_err(Failure::Model)?;
    Ok((model, profile))
}

/// The paper text with one edit; panics if `from` is not in it (so no case silently tests nothing).
fn edit(from: &str, to: &str) -> String {
    assert_eq!(
        PAPER.matches(from).count(),
        1,
        "fixture edit {from:?} must match exactly once"
    );
    PAPER.replace(from, to)
}

fn rejected(json: &str) -> Failure {
    match load(json) {
        Ok(_) => panic!("accepted invalid input:\n{json}"),
        Err(e) => e,
    }
}

fn assert_model_error(json: &str, want: &str) {
    match rejected(json) {
        Failure::Model(e) => assert_eq!(e.to_string(), want),
        f => panic!("expected a validation error {want:?}, got {f:?}"),
    }
}

fn assert_parse_error(json: &str, want: &[&str]) {
    match rejected(json) {
        Failure::Parse(msg) => {
            for w in want {
                assert!(msg.contains(w), "message {msg:?} lacks {w:?}");
            }
        }
        f => panic!("expected a parse error containing {want:?}, got {f:?}"),
    }
}

#[test]
fn paper_fixture_is_valid() {
    let (model, profile) = load(PAPER).unwrap();
    assert_eq!(model.n(), 3);
    assert_eq!(model.total_mass(), 287_200.0);
    assert!((profile.cruise_speed() - 17.7181).abs() < 1e-4);
}

#[test]
fn the_scenario_file_parses() {
    // The model sections of the shipped scenario parse and validate.
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../scenarios/paper.json"
    ))
    .unwrap();
    let v: serde_json::Value = serde_json::from_str(&text).unwrap();
    let train: TrainParams = serde_json::from_value(v["train"].clone()).unwrap();
    let track: TrackParams = serde_json::from_value(v["track"].clone()).unwrap();
    let profile: ProfileParams = serde_json::from_value(v["profile"].clone()).unwrap();
    let rho: Vec<f64> = serde_json::from_value(v["faults"]["rho"].clone()).unwrap();
    TrainModel::new(&train, &track, &rho).unwrap();
    Profile::from_params(&profile).unwrap();
}

#[test]
fn unknown_field() {
    assert_parse_error(
        &edit(r#""g": 9.8"#, r#""g": 9.8, "davis_d": 1"#),
        &["unknown field `davis_d`"],
    );
    assert_parse_error(
        &edit(
            r#""tunnel_length_m": 5000"#,
            r#""tunnel_length_m": 5000, "tunnel": true"#,
        ),
        &["unknown field `tunnel`"],
    );
    assert_parse_error(
        &edit(
            r#""accel_mps2": 0.8"#,
            r#""accel_mps2": 0.8, "jerk_mps3": 1"#,
        ),
        &["unknown field `jerk_mps3`"],
    );
}

#[test]
fn missing_field() {
    assert_parse_error(
        &edit(r#""spacing_m": 46.6, "#, ""),
        &["missing field `spacing_m`"],
    );
    assert_parse_error(
        &edit(r#", "accel_mps2": 0.8"#, ""),
        &["missing field `accel_mps2`"],
    );
}

#[test]
fn g_is_optional() {
    let (model, _) = load(&edit(r#", "g": 9.8"#, "")).unwrap();
    assert_eq!(model.g(), 9.8);
}

#[test]
fn wrong_length_per_unit_array() {
    assert_model_error(
        &edit(r#""davis_b": 0.0622"#, r#""davis_b": [0.0622, 0.0622]"#),
        "train.davis_b = an array of 2 entries: expected a number or an array of 3 numbers (one per unit)",
    );
    // The right length is accepted.
    load(&edit(
        r#""davis_b": 0.0622"#,
        r#""davis_b": [0.0622, 0.06, 0.07]"#,
    ))
    .unwrap();
}

#[test]
fn negative_per_unit_entry() {
    assert_model_error(
        &edit(r#""davis_a": 2.031"#, r#""davis_a": [2.031, -1, 2]"#),
        "train.davis_a[1] = -1: expected a finite number >= 0",
    );
}

#[test]
fn wrong_type() {
    assert_parse_error(
        &edit(r#""davis_a": 2.031"#, r#""davis_a": "high""#),
        &[
            "invalid type: string \"high\"",
            "expected a number or an array of numbers",
        ],
    );
}

#[test]
fn negative_mass() {
    assert_model_error(
        &edit("[95800, 95600, 95800]", "[95800, -5, 95800]"),
        "train.masses_kg[1] = -5: expected a finite number > 0",
    );
}

#[test]
fn no_units() {
    assert_model_error(
        &edit("[95800, 95600, 95800]", "[]").replace("[1, 0.8, 0.6]", "[]"),
        "train.masses_kg = []: expected at least one power unit",
    );
}

#[test]
fn overflowing_numbers() {
    // JSON has no NaN/inf; a literal beyond f64 is refused by the parser with its position
    // (serde_json does not know the field path at that point).
    assert_parse_error(&edit("95600", "1e400"), &["number out of range", "line 2"]);
    // Finite masses whose sum overflows are caught by validation.
    assert_model_error(
        &edit("[95800, 95600, 95800]", "[1.7e308, 1.7e308, 1]"),
        "train.masses_kg = a total mass of inf: expected masses whose sum is finite",
    );
}

#[test]
fn zero_spacing_and_stiffness() {
    assert_model_error(
        &edit(r#""spacing_m": 46.6"#, r#""spacing_m": 0"#),
        "train.spacing_m = 0: expected a finite number > 0",
    );
    assert_model_error(
        &edit(
            r#""coupler_stiffness": 80000"#,
            r#""coupler_stiffness": -80000"#,
        ),
        "train.coupler_stiffness = -80000: expected a finite number > 0",
    );
    assert_model_error(
        &edit(r#""g": 9.8"#, r#""g": 0"#),
        "train.g = 0: expected a finite number > 0",
    );
}

#[test]
fn rho_out_of_range_or_wrong_length() {
    assert_model_error(
        &edit("[1, 0.8, 0.6]", "[1, 0.8, 1.2]"),
        "faults.rho[2] = 1.2: expected a number in (0, 1]",
    );
    assert_model_error(
        &edit("[1, 0.8, 0.6]", "[1, 0, 0.6]"),
        "faults.rho[1] = 0: expected a number in (0, 1]",
    );
    assert_model_error(
        &edit("[1, 0.8, 0.6]", "[1, 0.8]"),
        "faults.rho = an array of 2 entries: expected an array of 3 numbers (one per unit)",
    );
}

#[test]
fn bad_track() {
    assert_model_error(
        &edit(r#""curve_length_m": 1000"#, r#""curve_length_m": 0"#),
        "track.curve_length_m = 0: expected a finite number > 0",
    );
    assert_model_error(
        &edit(r#""slope_rad": 0.0087266"#, r#""slope_rad": 2"#),
        "track.slope_rad = 2: expected a finite angle in (-pi/2, pi/2)",
    );
}

#[test]
fn bad_segments() {
    let seg = |segs: &str| {
        edit(
            r#""tunnel_length_m": 5000"#,
            &format!(r#""tunnel_length_m": 5000, "segments": {segs}"#),
        )
    };
    assert_model_error(
        &seg(r#"[{"start_m": 100, "end_m": 100, "slope_rad": 0}]"#),
        "track.segments[0].end_m = 100: expected a position > start_m = 100",
    );
    assert_model_error(
        &seg(r#"[{"start_m": 0, "end_m": 500}, {"start_m": 400, "end_m": 900}]"#),
        "track.segments[1].start_m = 400: expected a position >= end_m = 500 of track.segments[0] \
         (segments sorted and non-overlapping)",
    );
    assert_model_error(
        &seg(
            r#"[{"start_m": 0, "end_m": 500}, {"start_m": 500, "end_m": 900, "tunnel_length_m": -1}]"#,
        ),
        "track.segments[1].tunnel_length_m = -1: expected a finite number >= 0",
    );
    assert_parse_error(
        &seg(r#"[{"start_m": 0, "end_m": 500, "grade": 0.01}]"#),
        &["unknown field `grade`"],
    );
    // Touching segments are fine.
    load(&seg(
        r#"[{"start_m": 0, "end_m": 500, "slope_rad": 0}, {"start_m": 500, "end_m": 900}]"#,
    ))
    .unwrap();
}

#[test]
fn bad_profile() {
    assert_model_error(
        &edit(r#""accel_mps2": 0.8"#, r#""accel_mps2": 0"#),
        "profile.accel_mps2 = 0: expected a finite number > 0",
    );
    assert_model_error(
        &edit(r#""duration_s": 150"#, r#""duration_s": -150"#),
        "profile.duration_s = -150: expected a finite number > 0",
    );
    assert_parse_error(
        &edit(r#""kind": "trapezoid""#, r#""kind": "sine""#),
        &["unknown variant `sine`", "trapezoid", "jerk_limited"],
    );
    assert_model_error(
        &edit(
            r#""accel_mps2": 0.8"#,
            r#""accel_mps2": 0.8, "jerk_mps3": -1"#,
        )
        .replace("trapezoid", "jerk_limited"),
        "profile.jerk_mps3 = -1: expected a finite number > 0",
    );
    assert_parse_error(
        &edit(r#""kind": "trapezoid""#, r#""kind": "jerk_limited""#),
        &["missing field `jerk_mps3`"],
    );
}

#[test]
fn unreachable_profile() {
    // 2265.3 m in 90 s at 0.8 m/s² is impossible: aT²/4 = 1620 m.
    match rejected(&edit(r#""duration_s": 150"#, r#""duration_s": 90"#)) {
        Failure::Model(e @ ModelError::Unreachable { .. }) => {
            let msg = e.to_string();
            assert!(
                msg.starts_with(
                    "profile (trapezoid): distance_m = 2265.3 cannot be reached in duration_s = 90"
                ),
                "{msg}"
            );
            // Needs T ≥ 2√(D/a) = 2√2831.625 = 2·53.21302 = 106.42604 s, or a ≥ 4D/T² = 9061.2/8100 = 1.118667.
            assert!(msg.contains("at most 1620.000000 m"), "{msg}");
            assert!(msg.contains("duration_s >= 106.4260"), "{msg}");
            assert!(msg.contains("accel_mps2 >= 1.118667"), "{msg}");
        }
        f => panic!("expected Unreachable, got {f:?}"),
    }
}
