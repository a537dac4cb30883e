//! `hexcpg walking`: the walking checks (`hexcpg_env::walking`) at a physics setting.

use hexcpg_env::walking::{walking_checks, walking_rates};
use hexcpg_env::PhysicsConfig;

use crate::flags::{JsonFlag, PhysicsFlags};
use crate::output::emit;

/// `hexcpg walking`'s flags.
#[derive(clap::Args)]
pub struct WalkingArgs {
    #[command(flatten)]
    physics: PhysicsFlags,
    /// Walk the battery this many times (1 to 1000) and count each check's passes: replicate 0
    /// is the fixed battery, replicate r >= 1 starts every run at the phase drawn from its seed
    /// and walks it on seed 4 r plus its own. Prints the counts; exits 0 (the rates are judged
    /// against the default's by scripts/walking_rates.py)
    #[arg(long, value_name = "N")]
    replicates: Option<u64>,
    #[command(flatten)]
    json: JsonFlag,
}

/// `hexcpg walking`: exit status 1 when a check fails.
pub fn run(a: &WalkingArgs) -> Result<(), String> {
    let mut physics = PhysicsConfig::default();
    a.physics.apply(&mut physics).map_err(|e| e.to_string())?;
    if let Some(n) = a.replicates {
        let r = walking_rates(&physics, n).map_err(|e| e.to_string())?;
        return emit(a.json.json, &r, || {
            let mut s = format!(
                "walking checks over {n} replicates at {} Hz, {} x {} PGS, {} stabilization\n",
                physics.rate_hz,
                physics.solver_iterations,
                physics.pgs_iterations,
                physics.stabilization_iterations
            );
            for c in &r.checks {
                s += &format!("  {:>4} of {n}  {}\n", c.passes, c.name);
            }
            s += &format!(
                "falls {} of {} runs\n",
                r.falls.iter().sum::<u64>(),
                n as usize * r.reports[0].runs.len()
            );
            s
        });
    }
    let r = walking_checks(&physics).map_err(|e| e.to_string())?;
    emit(a.json.json, &r, || {
        let mut s = format!(
            "walking checks at {} Hz, {} solver iteration(s) of {} PGS pass(es), {} stabilization pass(es)\n",
            physics.rate_hz, physics.solver_iterations, physics.pgs_iterations, physics.stabilization_iterations
        );
        for c in &r.checks {
            s += &format!("  {} {}\n", if c.passed { "pass" } else { "FAIL" }, c.name);
            for d in &c.detail {
                s += &format!("      {d}\n");
            }
        }
        s += &format!(
            "worst joint error {:.2} mm (bound {} mm): {}\n",
            r.worst_joint_error_mm,
            r.joint_error_bound_mm,
            if r.passed {
                "every check passed"
            } else {
                "a check FAILED"
            }
        );
        s
    })?;
    if !r.passed {
        use std::io::Write;
        std::io::stdout().flush().map_err(|e| e.to_string())?;
        std::process::exit(1);
    }
    Ok(())
}
