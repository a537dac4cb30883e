//! # hexcpg-server
//!
//! `hexcpg serve`: `HexCPG-v0` worlds served over DeepMind's **dm_env_rpc v1** protocol (one
//! bidirectional gRPC stream per client; CreateWorld, JoinWorld, Step, Reset, ResetWorld,
//! LeaveWorld, DestroyWorld; errors in-band as `google.rpc.Status`), so that a learner in another
//! process, on another machine or in another language can use the environment. The protocol
//! mapping (settings, specs, states, error codes, threading, limits) is docs/design.md section 13.
//!
//! | file | what |
//! |---|---|
//! | `proto/dm_env_rpc.proto` | the protocol's messages and service |
//! | [`world`] | one world: settings, generator, episode; the sequence rules |
//! | [`specs`] | the action and observation specs, by uid |
//! | [`tensor`] | tensors: packing, the protocol's shape rules, checks |
//! | [`service`] | the registry of worlds and the stream tasks |
//! | [`error`] | in-band errors (`google.rpc.Status`) |
//!
//! The episodes are the in-process env's: the same settings code ([`hexcpg_env::settings`])
//! and the same simulator, so the same episode seed and actions give the same observations and
//! rewards, bit for bit.

#![warn(missing_docs)]

pub mod error;
pub mod pool;
pub mod service;
pub mod specs;
pub mod tensor;
pub mod world;

/// The code generated from `proto/dm_env_rpc.proto` (package `dm_env_rpc.v1`).
#[allow(missing_docs, clippy::all)]
pub mod proto {
    tonic::include_proto!("dm_env_rpc.v1");
}

use std::net::SocketAddr;
use std::sync::Arc;
use std::time::Duration;

use tonic::transport::{Identity, Server, ServerTlsConfig};

/// How `hexcpg serve` runs.
#[derive(Debug, Clone)]
pub struct ServeConfig {
    /// Address to listen on; port 0 picks a free port. Default `127.0.0.1:50051`.
    pub listen: SocketAddr,
    /// Most worlds the server holds at once; CreateWorld past it is RESOURCE_EXHAUSTED.
    pub max_worlds: usize,
    /// Physics threads (0 = one per core); the async runtime never runs a physics step.
    pub threads: usize,
    /// Largest request or response message (bytes); a larger one ends its stream with
    /// RESOURCE_EXHAUSTED.
    pub max_message_bytes: usize,
    /// A world that no stream has joined for this long is destroyed (`None`: never).
    pub idle_timeout: Option<Duration>,
    /// PEM certificate chain and private key for TLS (rustls); `None`: plaintext.
    pub tls: Option<(Vec<u8>, Vec<u8>)>,
}

impl Default for ServeConfig {
    fn default() -> Self {
        ServeConfig {
            listen: "127.0.0.1:50051".parse().expect("a socket address"),
            max_worlds: 64,
            threads: 0,
            max_message_bytes: 4 << 20,
            idle_timeout: Some(Duration::from_secs(600)),
            tls: None,
        }
    }
}

/// Serves until Ctrl-C or SIGTERM (open streams get [`SHUTDOWN_GRACE`]); `on_bound` gets the bound address once the port is open
/// (`hexcpg serve` prints it).
pub fn run(cfg: ServeConfig, on_bound: impl FnOnce(SocketAddr)) -> Result<(), String> {
    let pool = pool::PhysicsPool::new(cfg.threads).map_err(|e| format!("physics threads: {e}"))?;
    let registry = Arc::new(service::Registry::new(cfg.max_worlds, pool));
    let runtime = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(1)
        .enable_all()
        .build()
        .map_err(|e| format!("async runtime: {e}"))?;
    runtime.block_on(async move {
        let listener = tokio::net::TcpListener::bind(cfg.listen)
            .await
            .map_err(|e| format!("--listen {}: {e}", cfg.listen))?;
        let bound = listener.local_addr().map_err(|e| e.to_string())?;
        on_bound(bound);
        if let Some(timeout) = cfg.idle_timeout {
            let reg = registry.clone();
            let period = (timeout / 4).clamp(Duration::from_millis(100), Duration::from_secs(5));
            tokio::spawn(async move {
                let mut tick = tokio::time::interval(period);
                loop {
                    tick.tick().await;
                    reg.destroy_idle(timeout);
                }
            });
        }
        let svc = proto::environment_server::EnvironmentServer::new(
            service::EnvironmentService::new(registry),
        )
        .max_decoding_message_size(cfg.max_message_bytes)
        .max_encoding_message_size(cfg.max_message_bytes);
        let mut builder = Server::builder();
        if let Some((cert, key)) = &cfg.tls {
            builder = builder
                .tls_config(ServerTlsConfig::new().identity(Identity::from_pem(cert, key)))
                .map_err(|e| format!("--tls-cert/--tls-key: {e}"))?;
        }
        // TCP_NODELAY: a step's small request and response go out at once, never held back by
        // Nagle's algorithm waiting for the peer's delayed ACK.
        let incoming =
            tonic::transport::server::TcpIncoming::from(listener).with_nodelay(Some(true));
        let (stop, stopped) = tokio::sync::oneshot::channel::<()>();
        let serve = builder
            .add_service(svc)
            .serve_with_incoming_shutdown(incoming, async {
                let _ = stopped.await;
            });
        tokio::pin!(serve);
        tokio::select! {
            r = &mut serve => return r.map_err(|e| format!("server: {e}")),
            _ = shutdown() => {}
        }
        // Stop accepting; streams still open get SHUTDOWN_GRACE to end, then the runtime goes.
        let _ = stop.send(());
        let _ = tokio::time::timeout(SHUTDOWN_GRACE, serve).await;
        Ok(())
    })
}

/// How long a stopping server waits for open streams before it exits anyway.
pub const SHUTDOWN_GRACE: Duration = Duration::from_secs(2);

/// Resolves at Ctrl-C or SIGTERM.
async fn shutdown() {
    let ctrl_c = tokio::signal::ctrl_c();
    #[cfg(unix)]
    {
        let mut term = tokio::signal::unix::signal(tokio::signal::unix::SignalKind::terminate())
            .expect("SIGTERM handler");
        tokio::select! {
            _ = ctrl_c => {},
            _ = term.recv() => {},
        }
    }
    #[cfg(not(unix))]
    {
        let _ = ctrl_c.await;
    }
}
