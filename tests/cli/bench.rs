//! `tether bench`: the speed reports, checked for consistency (never timed).

use serde_json::Value;

use crate::common::*;

#[test]
fn bench_sim_reports_agent_steps_per_second() {
    let out = tether()
        .args([
            "bench",
            "sim",
            "--agents",
            "200,300",
            "--threads",
            "1,2",
            "--steps",
            "5",
            "--json",
        ])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(0));
    let v: Value = serde_json::from_slice(&out.stdout).unwrap();
    let rows = v.as_array().expect("rows");
    // One row for each agents × threads asked for.
    let mut asked: Vec<(u64, u64)> = rows
        .iter()
        .map(|r| {
            (
                r["agents"].as_u64().unwrap(),
                r["threads"].as_u64().unwrap(),
            )
        })
        .collect();
    asked.sort_unstable();
    assert_eq!(asked, [(200, 1), (200, 2), (300, 1), (300, 2)]);
    for row in rows {
        let f = |k: &str| row[k].as_f64().unwrap_or_else(|| panic!("{k}: {row}"));
        let (agents, threads) = (f("agents"), f("threads"));
        assert_eq!(row["steps"], 5);
        // The rate is the agent-steps timed over the seconds they took, and the
        // per-thread rate that over the threads.
        let seconds = f("seconds");
        assert!(seconds > 0.0 && seconds.is_finite(), "{row}");
        let rate = f("agent_steps_per_second");
        assert!(
            (rate * seconds / (agents * 5.0) - 1.0).abs() < 1e-12,
            "{rate}/s over {seconds} s is not {agents} × 5 agent-steps"
        );
        let per_thread = f("agent_steps_per_second_per_thread");
        assert!((per_thread * threads / rate - 1.0).abs() < 1e-12, "{row}");
        // The heap the simulation holds: a whole number of bytes over the agents, at
        // least each agent's state (8 f64), input (2) and running metrics (8 words),
        // far from a whole page an agent.
        let bytes = f("bytes_per_agent");
        let total = bytes * agents;
        assert!((total - total.round()).abs() < 1e-6, "{total} bytes in all");
        assert!(
            (8.0 * 18.0..4096.0).contains(&bytes),
            "{bytes} bytes an agent"
        );
    }
}
