//! `hexcpg serve`: `HexCPG-v0` over dm_env_rpc v1 (gRPC), the hexcpg-server crate.

use std::net::SocketAddr;
use std::path::PathBuf;
use std::time::Duration;

use hexcpg_server::{run, ServeConfig};

use crate::flags::{check_flag, ThreadsFlag};

/// Largest `--max-worlds`.
const MAX_WORLDS: usize = 100_000;

/// `hexcpg serve`'s flags.
#[derive(clap::Args)]
pub struct ServeArgs {
    /// Address to listen on (IP:PORT); port 0 picks a free port. The bound address is printed
    /// as one line, `hexcpg serve: listening on IP:PORT`. A non-loopback address needs TLS
    /// (--tls-cert/--tls-key) or --insecure.
    #[arg(long, default_value = "127.0.0.1:50051")]
    listen: String,
    /// Most worlds at once, 1 to 100000; CreateWorld past it answers RESOURCE_EXHAUSTED.
    #[arg(long, default_value_t = 64)]
    max_worlds: usize,
    /// Physics threads (lanes; each world runs on one); the async runtime never runs a physics step.
    #[command(flatten)]
    threads: ThreadsFlag,
    /// Largest request or response (bytes), 1024 to 2^30; a larger one ends its stream with
    /// RESOURCE_EXHAUSTED.
    #[arg(long, default_value_t = 4 << 20)]
    max_message_bytes: usize,
    /// A world no stream has joined for this many seconds is destroyed (0: never), up to 10^6.
    #[arg(long, default_value_t = 600.0)]
    idle_timeout: f64,
    /// PEM certificate chain for TLS (rustls); needs --tls-key.
    #[arg(long, requires = "tls_key")]
    tls_cert: Option<PathBuf>,
    /// PEM private key for TLS; needs --tls-cert.
    #[arg(long, requires = "tls_cert")]
    tls_key: Option<PathBuf>,
    /// Allow a non-loopback --listen without TLS (anyone who reaches the port can create
    /// worlds and use CPU).
    #[arg(long)]
    insecure: bool,
}

/// Checks the flags into a [`ServeConfig`].
fn config(a: &ServeArgs) -> Result<ServeConfig, String> {
    let listen: SocketAddr = a.listen.parse().map_err(|_| {
        format!(
            "--listen must be IP:PORT (e.g. 127.0.0.1:50051), got {:?}",
            a.listen
        )
    })?;
    check_flag("--max-worlds", a.max_worlds as f64, 1.0, MAX_WORLDS as f64)?;
    a.threads.check()?;
    check_flag(
        "--max-message-bytes",
        a.max_message_bytes as f64,
        1024.0,
        (1u64 << 30) as f64,
    )?;
    check_flag("--idle-timeout", a.idle_timeout, 0.0, 1e6)?;
    let tls = match (&a.tls_cert, &a.tls_key) {
        (Some(c), Some(k)) => {
            let read = |p: &PathBuf, flag: &str| {
                std::fs::read(p).map_err(|e| format!("{flag} {}: {e}", p.display()))
            };
            Some((read(c, "--tls-cert")?, read(k, "--tls-key")?))
        }
        _ => None,
    };
    if !listen.ip().is_loopback() && tls.is_none() && !a.insecure {
        return Err(format!(
            "--listen {listen} is not a loopback address: give --tls-cert and --tls-key, or \
             --insecure to serve it in plaintext"
        ));
    }
    Ok(ServeConfig {
        listen,
        max_worlds: a.max_worlds,
        threads: a.threads.threads,
        max_message_bytes: a.max_message_bytes,
        idle_timeout: (a.idle_timeout > 0.0).then(|| Duration::from_secs_f64(a.idle_timeout)),
        tls,
    })
}

/// Serves until Ctrl-C or SIGTERM.
pub fn run_serve(a: &ServeArgs) -> Result<(), String> {
    let cfg = config(a)?;
    run(cfg, |addr| {
        use std::io::Write;
        println!("hexcpg serve: listening on {addr}");
        let _ = std::io::stdout().flush();
    })
}
