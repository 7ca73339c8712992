//! Shared by the runtime's game tests: a scenario file of user uncontrollables and `hold`
//! behaviours around a formula, with no scene (the runs exercise the task planner and the
//! environment, not the motion side), and the planner census's draw of a random spec.

use rand::RngExt;
use rand_chacha::ChaCha8Rng;
use rtlplan_logic::Formula;

/// The scenario file text: `formula` under `assume`, uncontrollables `unc` (source `user`),
/// controllables `ctrl` (behaviour `hold`).
pub fn scenario_toml(formula: &str, assume: &[&str], unc: &[&str], ctrl: &[&str]) -> String {
    let mut s = format!("name = \"generated\"\nformula = \"{formula}\"\n");
    if !assume.is_empty() {
        let list: Vec<String> = assume.iter().map(|a| format!("\"{a}\"")).collect();
        s.push_str(&format!("assume = [{}]\n", list.join(", ")));
    }
    s.push('\n');
    for u in unc {
        s.push_str(&format!(
            "[[uncontrollable]]\nname = \"{u}\"\nsource = \"user\"\n\n"
        ));
    }
    for c in ctrl {
        s.push_str(&format!(
            "[[controllable]]\nname = \"{c}\"\nbehaviour = \"hold\"\n\n"
        ));
    }
    s.push_str(
        "[scene]\nname = \"generated\"\nsolids = []\nobjects = []\nfloor_z_m = -0.9\n\n[robot]\nq0_rad = [0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785]\n",
    );
    s
}

/// The planner census's draw (planner/tests/synthesis.rs): a random RTL spec over the first
/// 1..=|unc| uncontrollables and 2..=|ctrl| controllables, of size 1..=`max_size`. Returns the
/// spec and the numbers of uncontrollables and controllables it may use.
pub fn random_spec(
    rng: &mut ChaCha8Rng,
    unc: &[&str],
    ctrl: &[&str],
    max_size: usize,
) -> (Formula, usize, usize) {
    let nu = rng.random_range(1..=unc.len());
    let nc = rng.random_range(2..=ctrl.len());
    let size = rng.random_range(1..=max_size);
    let f = rtlplan_logic::random::rtl_spec(rng, &unc[..nu], &ctrl[..nc], size);
    (f, nu, nc)
}
