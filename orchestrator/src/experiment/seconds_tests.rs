//! Every duration of the experiment file is a bounded number of seconds: a value out of its
//! bounds is refused when the file is read, and the error names the field and the bound.

use super::*;

const MINIMAL: &str =
    "name = \"t\"\nkind = \"coin\"\nseed = 1\n[coin]\n[[rigs]]\nid = \"rig0\"\nkind = \"sim\"\n";

/// Every seconds field: where it is written, its path in an error, and whether 0 (none) is
/// allowed.
const FIELDS: [(&str, &str, &str, bool); 11] = [
    ("timeouts", "connect_s", "timeouts.connect_s", false),
    ("timeouts", "reply_s", "timeouts.reply_s", false),
    ("timeouts", "stop_s", "timeouts.stop_s", false),
    ("timeouts", "activity_s", "timeouts.activity_s", false),
    ("timeouts", "operator_s", "timeouts.operator_s", false),
    ("supervision", "backoff_s", "supervision.backoff_s", true),
    (
        "supervision",
        "restart_window_s",
        "supervision.restart_window_s",
        false,
    ),
    ("supervision", "startup_s", "supervision.startup_s", false),
    ("leases", "quantum_s", "leases.quantum_s", true),
    ("leases", "deadline_s", "leases.deadline_s", true),
    (
        "rigs",
        "smart_camera_cycle_s",
        "smart_camera_cycle_s",
        false,
    ),
];

/// The minimal file with `field = value` in its section (a rig's field on the rig).
fn with(section: &str, field: &str, value: &str) -> String {
    if section == "rigs" {
        format!("{MINIMAL}{field} = {value}\n")
    } else {
        format!("{MINIMAL}[{section}]\n{field} = {value}\n")
    }
}

fn load(text: &str) -> Result<Experiment, String> {
    Experiment::parse(text, "t.toml").map_err(|e| e.to_string())
}

#[test]
fn every_seconds_field_refuses_values_out_of_bounds_naming_field_and_bound() {
    for (section, field, path, zero_ok) in FIELDS {
        let mut bad = vec![
            ("1e20", "beyond the bound of 1000000 s"),
            ("1e7", "beyond the bound of 1000000 s"),
            ("nan", "is not a finite number of seconds"),
            ("inf", "is not a finite number of seconds"),
            ("-inf", "is not a finite number of seconds"),
        ];
        if zero_ok {
            bad.push(("-1", "-1 s must be at least 0 s"));
        } else {
            bad.push(("-1", "-1 s must be more than 0 s"));
            bad.push(("0", "0 s must be more than 0 s"));
            bad.push(("0.0", "0 s must be more than 0 s"));
        }
        for (value, bound) in bad {
            let m = load(&with(section, field, value)).expect_err(&format!("{field} = {value}"));
            assert!(m.contains(&format!("`{path}`")), "{field} = {value}: {m}");
            assert!(m.contains(bound), "{field} = {value}: {m}");
            assert!(m.contains("t.toml") && m.contains("line"), "{m}");
        }
    }
}

#[test]
fn every_seconds_field_takes_a_value_within_bounds_as_written() {
    for (section, field, _, zero_ok) in FIELDS {
        let values: &[&str] = if zero_ok {
            &["0", "0.5", "60"]
        } else {
            &["0.5", "7", "1e6"]
        };
        for value in values {
            let text = with(section, field, value);
            let e = load(&text).unwrap_or_else(|m| panic!("{field} = {value}: {m}"));
            // The copy a run writes (`experiment.toml`) reads back the same.
            let copy = toml::to_string(&e).unwrap();
            assert_eq!(load(&copy).unwrap(), e, "{copy}");
        }
    }
}

#[test]
fn a_rig_duration_out_of_bounds_names_the_rig_and_its_field() {
    let m = load(&with("rigs", "smart_camera_cycle_s", "1e20")).unwrap_err();
    assert!(
        m.contains("`rigs[0]`") && m.contains("rig \"rig0\" (kind = \"sim\")"),
        "{m}"
    );
    assert!(m.contains("`smart_camera_cycle_s`"), "{m}");
    assert!(
        m.contains("100000000000000000000 s is beyond the bound"),
        "{m}"
    );
    assert_eq!(
        m.matches("smart_camera_cycle_s").count(),
        1,
        "named once: {m}"
    );
}

#[test]
fn the_stop_timeout_that_used_to_panic_after_the_last_run_is_refused_at_load() {
    let m = load(&with("timeouts", "stop_s", "1e20")).unwrap_err();
    assert!(m.contains("`timeouts.stop_s`"), "{m}");
    assert!(m.contains("line 9, column 10"), "{m}");
    assert!(m.contains("beyond the bound of 1000000 s"), "{m}");
}

#[test]
fn defaults_are_the_documented_durations() {
    let e = load(MINIMAL).unwrap();
    let t = &e.timeouts;
    assert_eq!(
        [t.connect_s, t.reply_s, t.stop_s, t.activity_s, t.operator_s].map(|s| s.get()),
        [20.0, 10.0, 5.0, 30.0, 600.0]
    );
    let s = &e.supervision;
    assert_eq!(
        (
            s.backoff_s.get(),
            s.restart_window_s.get(),
            s.startup_s.get()
        ),
        (0.1, 300.0, 30.0)
    );
    assert_eq!(
        (e.leases.quantum_s.get(), e.leases.deadline_s.get()),
        (0.0, 0.0)
    );
    match &e.rigs[0] {
        RigSpec::Sim(r) => assert_eq!(r.smart_camera_cycle_s.get(), 2.0),
        other => panic!("{other:?}"),
    }
}
