//! The structure adapter through the component interface: save/restore repeats a
//! step bit for bit (also across stick/slip transitions), serialisation round-trips,
//! and the explicit master drives it with a prescribed moment.

use std::sync::Arc;

use slosh_coupler::components::SignalTable;
use slosh_structure::StructureComponent;
use slosh_coupler::{get_by_name, set_by_name, CoSimulation, Component, Scheme, System};
use slosh_structure::{LinearInput, RollParams, Sinusoid, SphericRoll};

fn roll_component() -> StructureComponent<SphericRoll> {
    let motion = Arc::new(Sinusoid::new(-0.1, 1.957, 0.0, 0.0).unwrap());
    let model = SphericRoll::new(RollParams::default(), motion, 0.0, 0.0, 0.0, 5e-4).unwrap();
    StructureComponent::new("structure", model)
}

fn outputs(c: &mut dyn Component) -> Vec<u64> {
    ["phi", "phi_dot", "phi_ddot", "xi", "work_fluid"].iter().map(|n| get_by_name(c, n).unwrap().to_bits()).collect()
}

fn transitions(c: &StructureComponent<SphericRoll>) -> u64 {
    c.model().state().transitions
}

#[test]
fn restore_repeats_steps_bit_for_bit_across_stick_slip() {
    let mut c = roll_component();
    c.initialize(0.0).unwrap();
    let dt = 0.01;
    let mut t = 0.0;
    let mut crossed = 0;
    for k in 0..400 {
        set_by_name(&mut c, "Q_fluid", 0.3 * (k as f64 * 0.05).sin()).unwrap();
        c.set_real_input_derivative(0, 0.7).unwrap();
        let before = transitions(&c);
        let saved = c.save_state().unwrap();
        c.do_step(t, dt).unwrap();
        let first = outputs(&mut c);
        let changed = transitions(&c) != before;
        c.restore_state(&saved).unwrap();
        c.do_step(t, dt).unwrap();
        assert_eq!(first, outputs(&mut c), "step {k} differs after restore");
        // Serialised state: the same again.
        let bytes = c.serialize_state(&saved).unwrap();
        let back = c.deserialize_state(&bytes).unwrap();
        c.restore_state(&back).unwrap();
        c.do_step(t, dt).unwrap();
        assert_eq!(first, outputs(&mut c), "step {k} differs after deserialisation");
        if changed {
            crossed += 1;
        }
        t += dt;
    }
    assert!(crossed >= 3, "the run should cross stick/slip transitions (crossed {crossed})");
}

#[test]
fn parameters_are_variables_and_fixed_after_initialisation() {
    let mut c = roll_component();
    assert_eq!(get_by_name(&mut c, "I0").unwrap(), 26.9);
    set_by_name(&mut c, "B_phi", 1.0).unwrap();
    assert_eq!(get_by_name(&mut c, "B_phi").unwrap(), 1.0);
    assert!(set_by_name(&mut c, "I0", -1.0).unwrap_err().to_string().contains("I0"));
    c.initialize(0.0).unwrap();
    assert!(set_by_name(&mut c, "B_phi", 2.0).is_err());
    let e = c.value_ref("nope").unwrap_err().to_string();
    assert!(e.contains("nope") && e.contains("phi_dot"), "{e}");
}

#[test]
fn staggered_master_feeds_a_tabulated_moment_as_a_ramp() {
    // A moment rising linearly: the structure must see exactly the linear ramp, so the
    // result equals a direct integration with LinearInput over the whole run.
    let t: Vec<f64> = vec![0.0, 10.0];
    let q = vec![0.0, 5.0];
    let mut sys = System::new();
    sys.add(Box::new(SignalTable::new("fluid", t, vec![("Q_fluid".into(), q)]).unwrap())).unwrap();
    sys.add(Box::new(roll_component())).unwrap();
    sys.connect("fluid.Q_fluid", "structure.Q_fluid").unwrap();
    let mut sim = CoSimulation::new(sys, Scheme::ExplicitSerial, 0.0, 0.01).unwrap();
    sim.initialize().unwrap();
    for _ in 0..300 {
        sim.step().unwrap();
    }
    let phi = sim.system_mut().get("structure.phi").unwrap();

    let motion = Arc::new(Sinusoid::new(-0.1, 1.957, 0.0, 0.0).unwrap());
    let mut direct = SphericRoll::new(RollParams::default(), motion, 0.0, 0.0, 0.0, 5e-4).unwrap();
    for k in 0..300 {
        direct.step(0.01, LinearInput { value: 0.5 * k as f64 * 0.01, slope: 0.5 }).unwrap();
    }
    assert!((phi - direct.state().phi).abs() < 1e-12, "{phi} vs {}", direct.state().phi);
}

#[test]
fn connections_are_checked_by_name_and_causality() {
    let mut sys = System::new();
    sys.add(Box::new(roll_component())).unwrap();
    sys.add(Box::new(SignalTable::new("fluid", vec![0.0, 1.0], vec![("Q_fluid".into(), vec![0.0, 1.0])]).unwrap())).unwrap();
    let e = sys.connect("fluid.Q", "structure.Q_fluid").unwrap_err().to_string();
    assert!(e.contains("no variable `Q`"), "{e}");
    let e = sys.connect("structure.Q_fluid", "fluid.Q_fluid").unwrap_err().to_string();
    assert!(e.contains("not an output") || e.contains("not an input"), "{e}");
    let e = sys.connect("fluid.Q_fluid", "structure.phi").unwrap_err().to_string();
    assert!(e.contains("not an input"), "{e}");
    sys.connect("fluid.Q_fluid", "structure.Q_fluid").unwrap();
    assert!(sys.connect("fluid.Q_fluid", "structure.Q_fluid").is_err());
}

/// The one table of the roll parameters names the case file's keys (serde's), in order,
/// reads and writes each field, and is what the component lists and sets.
#[test]
fn the_roll_parameter_table_is_the_case_files_and_the_components() {
    let p = RollParams { i0: 1.0, m: 2.0, s_g: -3.0, k_df: 4.0, b_phi: 5.0, g: 6.0 };
    let json = serde_json::to_value(p).unwrap();
    let keys: Vec<&str> = json.as_object().unwrap().keys().map(String::as_str).collect();
    let mut names: Vec<&str> = RollParams::TABLE.iter().map(|d| d.name).collect();
    names.sort_unstable();
    let mut sorted = keys.clone();
    sorted.sort_unstable();
    assert_eq!(sorted, names);
    for (k, d) in RollParams::TABLE.iter().enumerate() {
        assert_eq!(d.get(&p), json[d.name].as_f64().unwrap(), "{}", d.name);
        assert_eq!(d.get(&p), (k + 1) as f64 * if d.name == "S_G" { -1.0 } else { 1.0 }, "{} out of order", d.name);
        let mut q = p;
        *(d.field)(&mut q) = 10.0;
        assert_eq!(d.get(&q), 10.0);
        assert_eq!(RollParams::parameter(d.name).map(|x| x.name), Some(d.name));
    }
    assert!(RollParams::parameter("K_dff").is_none());
    let c = roll_component();
    let listed: Vec<&str> = slosh_structure::RollModel::parameters(c.model()).iter().map(|(n, _, _)| *n).collect();
    assert_eq!(listed, RollParams::TABLE.iter().map(|d| d.name).collect::<Vec<_>>());
}
