//! Shared by the runtime's game tests: a scenario file of user uncontrollables and `hold`
//! behaviours around a formula, with no scene (the runs exercise the task planner and the
//! environment, not the motion side).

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
