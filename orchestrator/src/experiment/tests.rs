//! The experiment file's format and validation: every wrong field is named.

use super::*;
use temper_protocol::control::ActorKind;

fn err(text: &str) -> String {
    Experiment::parse(text, "test.toml")
        .unwrap_err()
        .to_string()
}

const MINIMAL: &str =
    "name = \"t\"\nkind = \"coin\"\nseed = 1\n[coin]\n[[rigs]]\nid = \"rig0\"\nkind = \"sim\"\n";

#[test]
fn lease_and_supervision_settings_are_checked_by_name() {
    let with = |extra: &str| err(&format!("{MINIMAL}{extra}"));
    assert!(
        with("[supervision]\nactors = { cammera = \"always\" }\n")
            .contains("[supervision.actors] `cammera` is not an actor kind; one of: simulator"),
    );
    let m = with("[supervision]\nstartup_s = 0.0\n");
    assert!(
        m.contains("`supervision.startup_s`") && m.contains("must be more than 0 s"),
        "{m}"
    );
    let m = with("[supervision]\nrestart_window_s = -1.0\n");
    assert!(m.contains("`supervision.restart_window_s`"), "{m}");
    let m = with("[leases]\nquantum_s = -2.0\n");
    assert!(
        m.contains("`leases.quantum_s`") && m.contains("-2 s must be at least 0 s"),
        "{m}"
    );
    let m = with("[supervision]\nbackoff_s = 61\n");
    assert!(
        m.contains("[supervision] `backoff_s` = 61 must be within 0–60 s"),
        "{m}"
    );
    assert!(with("[leases]\nquantum = 5\n").contains("unknown field `quantum`"));
    let emulated_realtime = MINIMAL.replace(
        "kind = \"sim\"\n",
        "kind = \"sim\"\nservo_bus = \"emulated-dynamixel\"\nrealtime = true\n",
    );
    assert!(err(&emulated_realtime).contains("needs `realtime = false`"));
    let ok = Experiment::parse(
        &format!(
            "{MINIMAL}[leases]\nquantum_trials = 5\n[supervision]\nrestart = \"always\"\n\
             actors = {{ learner = \"never\" }}\n"
        ),
        "t",
    )
    .unwrap();
    assert_eq!(ok.leases.quantum_trials, 5);
    assert_eq!(ok.supervision.policy(ActorKind::Camera), Restart::Always);
    assert_eq!(ok.supervision.policy(ActorKind::Learner), Restart::Never);
}

#[test]
fn the_embedded_default_runs_both_papers() {
    let e = Experiment::default_experiment();
    assert_eq!(
        e.kinds(),
        [ExperimentKind::Graspability, ExperimentKind::Coin]
    );
    let g = e.graspability_settings();
    assert_eq!(g.objects, temper_protocol::s0_world::ObjectKind::ALL);
    assert_eq!(g.methods().len(), 5);
    assert!(g.seeds >= 20);
    let c = e.coin_settings();
    assert_eq!(
        (c.episodes, c.epochs, c.alpha, c.gamma),
        (500, 50, 0.3, 0.7)
    );
    assert_eq!(c.epsilon, vec![1.0, 0.3]);
    assert_eq!(e.rigs.len(), 2);
}

#[test]
fn the_impulsiveness_sweep_is_13_gammas_from_1e_3_to_1e3_on_every_object() {
    let e = Experiment::built_in("impulsiveness-sweep").unwrap();
    let g = e.graspability_settings();
    let gammas: Vec<f64> = g
        .methods()
        .iter()
        .map(|m| match m {
            temper_graspability::Method::M4 { gamma } => *gamma,
            other => panic!("{other:?}"),
        })
        .collect();
    assert_eq!(gammas.len(), 13);
    assert!((gammas[0] - 1e-3).abs() < 1e-15 && (gammas[12] - 1e3).abs() < 1e-9);
    assert!((gammas[6] - 1.0).abs() < 1e-12);
    assert_eq!(g.objects.len(), 3);
    assert!(g.seeds >= 20);
    assert!(Experiment::built_in("papers").is_some());
    assert!(Experiment::built_in("nope").is_none());
}

#[test]
fn a_minimal_file_takes_table_v_defaults() {
    let e = Experiment::parse(MINIMAL, "t").unwrap();
    assert_eq!(e.coin_settings(), &CoinSettings::default());
}

#[test]
fn an_unknown_field_is_named_with_its_place() {
    let m = err(&MINIMAL.replace("[coin]\n", "[coin]\nepsilonn = [0.1]\n"));
    assert!(m.contains("unknown field `epsilonn`"), "{m}");
    assert!(m.contains("test.toml"), "{m}");
    assert!(m.contains("line 5"), "{m}");
    let m = err(&format!("colour = 1\n{MINIMAL}"));
    assert!(m.contains("unknown field `colour`"), "{m}");
    let m = err(&MINIMAL.replace("kind = \"sim\"", "kind = \"sim\"\nport = 3"));
    assert!(m.contains("unknown field `port`"), "{m}");
}

#[test]
fn wrong_types_and_values_are_named() {
    assert!(err(&MINIMAL.replace("seed = 1", "seed = \"one\"")).contains("seed"));
    assert!(
        err(&MINIMAL.replace("kind = \"coin\"", "kind = \"dice\""))
            .contains("`kind` to be \"graspability\", \"coin\" or a list of them")
    );
    assert!(err(&MINIMAL.replace("[coin]\n", "[coin]\nalpha = 1.5\n")).contains("`alpha` = 1.5"));
    assert!(
        err(&MINIMAL.replace("[coin]\n", "[coin]\nepsilon = [0.2, 2.0]\n"))
            .contains("`epsilon` value 2")
    );
    assert!(err(&MINIMAL.replace("[coin]\n", "[coin]\nepisodes = 0\n")).contains("`episodes`"));
    assert!(err(&MINIMAL.replace("[coin]\n", "")).contains("needs a [coin] section"));
    assert!(err(&MINIMAL.replace("rig0", "rig 0")).contains("rig id"));
    assert!(
        err(&format!(
            "{MINIMAL}[[rigs]]\nid = \"rig0\"\nkind = \"sim\"\n"
        ))
        .contains("appears twice")
    );
    assert!(
        err(&MINIMAL.replace(
            "kind = \"sim\"",
            "kind = \"sim\"\ncamera_bind = \"nowhere\""
        ))
        .contains("camera_bind")
    );
    assert!(err(&MINIMAL.replace("name = \"t\"\n", "")).contains("missing field `name`"));
    assert!(
        err(&MINIMAL.replace("kind = \"coin\"", "kind = \"graspability\""))
            .contains("[coin] section needs `coin`")
    );
    assert!(
        err(&MINIMAL.replace("kind = \"coin\"", "kind = [\"coin\", \"coin\"]")).contains("twice")
    );
    assert!(
        err(&format!(
            "{}[graspability]\nseeds = 0\n",
            MINIMAL.replace("kind = \"coin\"", "kind = [\"graspability\", \"coin\"]")
        ))
        .contains("[graspability] `seeds`")
    );
    let s0 = |section: &str| {
        err(&format!(
            "{}{section}",
            MINIMAL.replace("kind = \"coin\"", "kind = [\"graspability\", \"coin\"]")
        ))
    };
    assert!(s0("[graspability]\nobjectz = [\"cube\"]\n").contains("unknown field `objectz`"));
    assert!(s0("[graspability]\nobjects = [\"dice\"]\n").contains("unknown variant `dice`"));
    assert!(s0("[[graspability.methods]]\nmethod = \"M5\"\n").contains("unknown variant `M5`"));
    assert!(
        s0("[[graspability.methods]]\nmethod = \"M4\"\ngamma_log_grid = { from = 1.0, to = 0.5, points = 3 }\n")
            .contains("gamma_log_grid")
    );
    assert!(s0("[graspability]\nresolution = [8, 8]\n").contains("`resolution`"));
}

#[test]
fn a_file_that_cannot_be_read_names_its_cause_once() {
    let dir = std::env::temp_dir();
    let e = Experiment::load(&dir).unwrap_err();
    assert!(matches!(e, ExperimentError::Read { .. }), "{e}");
    // As `temper` prints it: the error and its chain of causes.
    let shown = format!("{:#}", anyhow::Error::from(e));
    assert!(
        shown.starts_with(&format!("cannot read experiment file {}", dir.display())),
        "{shown}"
    );
    assert_eq!(shown.matches("Is a directory").count(), 1, "{shown}");
}

#[test]
fn table_v_defaults_come_from_the_coin_model() {
    let c = CoinSettings::default();
    use temper_coin::table_v;
    assert_eq!(
        (c.episodes, c.epochs, c.alpha, c.gamma, c.epsilon.as_slice()),
        (
            table_v::EPISODES,
            table_v::EPOCHS,
            table_v::ALPHA,
            table_v::GAMMA,
            [table_v::EPSILON].as_slice()
        )
    );
}

#[test]
fn a_lab_of_several_hosts_is_checked_by_name() {
    let rig =
        |extra: &str| MINIMAL.replace("kind = \"sim\"\n", &format!("kind = \"sim\"\n{extra}"));
    let cluster = "[cluster]\nlisten = [\"tcp/127.0.0.1:7447\"]\n";
    let m = err(&rig("host = \"A\"\n"));
    assert!(
        m.contains("rig \"rig0\"") && m.contains("need a [cluster] section"),
        "{m}"
    );
    let m = err(&format!(
        "{}{cluster}",
        rig("host = \"A\"\nlabels = [\"sim\"]\n")
    ));
    assert!(m.contains("not both"), "{m}");
    let m = err(&format!("{}{cluster}", rig("host = \"lab pc\"\n")));
    assert!(
        m.contains("`host`: `lab pc` must be 1-32 characters"),
        "{m}"
    );
    let m = err(&format!(
        "{}{cluster}",
        rig("labels = [\"sim\"]\nservo_bus = \"emulated-dynamixel\"\n")
    ));
    assert!(
        m.contains("emulated Dynamixel bus runs on the orchestrator's host only"),
        "{m}"
    );
    let m = err(&format!(
        "{MINIMAL}[cluster]\nlisten = [\"tcp/10.0.0.1:7447\"]\n"
    ));
    assert!(m.contains("set `plain_tcp = true`"), "{m}");
    let m = err(&format!(
        "{MINIMAL}[cluster]\nlisten = [\"udp/10.0.0.1:7447\"]\n"
    ));
    assert!(m.contains("is not `tcp/<ip>:<port>`"), "{m}");
    let m = err(&format!("{MINIMAL}[cluster]\nlease = 1.0\n"));
    assert!(m.contains("unknown field `lease`"), "{m}");
    let m = err(&format!("{MINIMAL}[cluster]\nlease_s = 1e20\n"));
    assert!(
        m.contains("cluster.lease_s") && m.contains("beyond the bound"),
        "{m}"
    );
    // A valid lab file reads back from its run copy unchanged.
    let text = format!("{}{cluster}plain_tcp = true\n", rig("labels = [\"sim\"]\n"));
    let exp = Experiment::parse(&text, "lab.toml").unwrap();
    let copy = Experiment::parse(&toml::to_string(&exp).unwrap(), "copy.toml").unwrap();
    assert_eq!(exp, copy);
    assert_eq!(exp.rigs[0].placement(), (None, &["sim".to_string()][..]));
    // Without a [cluster], the run copy holds no cluster key at all.
    let one = Experiment::parse(MINIMAL, "t.toml").unwrap();
    assert!(!toml::to_string(&one).unwrap().contains("cluster"));
}
