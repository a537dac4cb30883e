//! `hexcpg walking`: the walking checks (`hexcpg_env::walking`) at a physics setting.

use hexcpg_env::walking::walking_checks;
use hexcpg_env::PhysicsConfig;

use crate::flags::{JsonFlag, PhysicsFlags};
use crate::output::emit;

/// `hexcpg walking`'s flags.
#[derive(clap::Args)]
pub struct WalkingArgs {
    #[command(flatten)]
    physics: PhysicsFlags,
    #[command(flatten)]
    json: JsonFlag,
}

/// `hexcpg walking`: exit status 1 when a check fails.
pub fn run(a: &WalkingArgs) -> Result<(), String> {
    let mut physics = PhysicsConfig::default();
    a.physics.apply(&mut physics).map_err(|e| e.to_string())?;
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
