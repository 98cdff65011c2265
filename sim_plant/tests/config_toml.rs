//! PlantWorldConfig as the plant node reads it: from the graph's TOML parameters table.

use sim_plant::{PlantWorld, PlantWorldConfig, Scenario};

const FULL: &str = r#"
[terrain]
scenario = "paper-b-rugged"
seed = 7
roughness = 0.01

[contact]
normal_stiffness = 6.0e4

[sensors]
seed = 42
[sensors.imu]
gyro_noise_density = 1.0e-4
[sensors.gps]
rate_hz = 5.0
dropouts = [{ start = 20.0, duration = 5.0 }]

[[pushes]]
start = 10.0
duration = 0.2
force = [0.0, 100.0, 0.0]

[[pushes]]
start = 12.0
duration = 0.1
force = [50.0, 0.0, 0.0]
point = [0.1, 0.0, 0.0]
"#;

#[test]
fn full_example_parses_and_builds() {
    let cfg: PlantWorldConfig = toml::from_str(FULL).expect("parses");
    assert_eq!(cfg.terrain.scenario, Scenario::PaperBRugged);
    assert_eq!(cfg.terrain.roughness, Some(0.01));
    assert_eq!(cfg.contact.normal_stiffness, 6.0e4);
    assert_eq!(cfg.contact.foot_radius, 0.02, "unset fields keep defaults");
    assert_eq!(cfg.sensors.gps.dropouts.len(), 1);
    assert_eq!(cfg.pushes.pushes.len(), 2);
    let world = PlantWorld::new(&cfg, 0.002).expect("builds");
    assert_eq!(world.pushes.force_at(10.1).0.y, 100.0);
    assert!(world.terrain.height(30.0, 0.0) != 0.0);
}

#[test]
fn empty_table_is_the_default_world() {
    let cfg: PlantWorldConfig = toml::from_str("").expect("parses");
    assert_eq!(cfg, PlantWorldConfig::default());
    assert!(PlantWorld::new(&cfg, 0.002).is_ok());
    // Defaults survive a round trip through TOML.
    let text = toml::to_string(&cfg).expect("serializes");
    let back: PlantWorldConfig = toml::from_str(&text).expect("parses back");
    assert_eq!(back, cfg);
}

#[test]
fn unknown_fields_and_scenarios_are_named() {
    let err = toml::from_str::<PlantWorldConfig>("[contact]\nstifness = 1.0\n").unwrap_err();
    assert!(err.to_string().contains("stifness"), "{err}");
    let err = toml::from_str::<PlantWorldConfig>("[sensors.gps]\nrate = 1.0\n").unwrap_err();
    assert!(err.to_string().contains("rate"), "{err}");
    let err = toml::from_str::<PlantWorldConfig>("[terrain]\nscenario = \"moon\"\n").unwrap_err();
    assert!(err.to_string().contains("moon"), "{err}");
    let err = toml::from_str::<PlantWorldConfig>("wind = 3\n").unwrap_err();
    assert!(err.to_string().contains("wind"), "{err}");
}

#[test]
fn out_of_range_values_name_the_dotted_field() {
    let cases = [
        (
            "[contact]\nnormal_damping = -1.0\n",
            "contact.normal_damping",
        ),
        ("[sensors.gps]\nrate_hz = 0.0\n", "sensors.gps.rate_hz"),
        (
            "[sensors.encoders]\ncounts_per_rev = 0.0\n",
            "sensors.encoders.counts_per_rev",
        ),
        (
            "[[pushes]]\nstart = -1.0\nduration = 0.2\nforce = [0.0, 1.0, 0.0]\n",
            "pushes[0].start",
        ),
        ("[terrain]\nroughness = 0.1\n", "terrain.roughness"),
    ];
    for (text, field) in cases {
        let cfg: PlantWorldConfig = toml::from_str(text).expect("parses");
        let msg = cfg.validate().unwrap_err().to_string();
        assert!(msg.starts_with(field), "{text}: {msg}");
    }
}
