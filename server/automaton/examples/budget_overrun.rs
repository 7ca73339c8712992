//! How far past its time budget a translation runs: prints, for budgets of
//! 0.2, 0.5, 1 and 2 s, the result and the wall time of translating 16
//! response obligations over 32 propositions (the hardening test's case).
//!
//! `cargo run --release -p rtlplan-automaton --example budget_overrun`

use std::time::{Duration, Instant};

use rtlplan_automaton::{TranslateOptions, translate};

fn main() {
    let f = (0..16)
        .map(|i| format!("G(u{i} -> F c{i})"))
        .collect::<Vec<_>>()
        .join(" & ");
    let f = rtlplan_logic::parse(&f).expect("parses");
    for ms in [200u64, 500, 1000, 2000] {
        let opts = TranslateOptions {
            time_budget: Duration::from_millis(ms),
            ..Default::default()
        };
        let t = Instant::now();
        let r = translate(&f, &opts);
        let took = t.elapsed();
        let overrun_ms = took.as_secs_f64() * 1e3 - ms as f64;
        println!(
            "{}",
            serde_json::json!({
                "budget_ms": ms,
                "wall_ms": (took.as_secs_f64() * 1e3).round(),
                "overrun_ms": overrun_ms.round(),
                "result": match &r { Ok(a) => format!("{} states", a.num_states()), Err(e) => e.to_string() },
            })
        );
    }
}
