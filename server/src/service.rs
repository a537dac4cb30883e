//! The dm_env_rpc `Environment` service: the registry of worlds and one task per stream.
//!
//! Each stream is served by a tokio task that answers its requests one by one, in order. Work
//! that simulates (a Step, and a Reset's first episode) runs on the world's physics lane
//! (`--threads` lanes, [`PhysicsPool`]), never on the async runtime, so a slow world never holds
//! up another stream's requests. A panic inside a world is caught on the pool: that request gets INTERNAL, the world
//! is dropped, and the server goes on.

use std::collections::HashMap;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::pin::Pin;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use tokio::sync::{mpsc, oneshot};
use tokio_stream::wrappers::ReceiverStream;
use tokio_stream::{Stream, StreamExt};
use tonic::{Code, Request, Response, Status, Streaming};

use crate::error::RpcError;
use crate::pool::PhysicsPool;
use crate::proto::environment_request::Payload as Req;
use crate::proto::environment_response::Payload as Resp;
use crate::proto::environment_server::Environment;
use crate::proto::*;
use crate::specs;
use crate::world::{World, WorldSettings};

/// One world in the registry.
struct Slot {
    world: WorldHandle,
    /// Whether a stream has joined it.
    joined: bool,
    /// Since when no stream has joined it (for `--idle-timeout`).
    idle_since: Instant,
}

/// A world and the physics lane it runs on (see [`PhysicsPool`]).
#[derive(Clone)]
struct WorldHandle {
    world: Arc<Mutex<World>>,
    lane: usize,
}

/// The worlds of a server and its limits.
pub struct Registry {
    worlds: Mutex<HashMap<String, Slot>>,
    max_worlds: usize,
    next_id: AtomicU64,
    pool: PhysicsPool,
    clock_seed: u64,
}

impl Registry {
    /// An empty registry allowing `max_worlds` worlds, simulating on `pool`.
    pub fn new(max_worlds: usize, pool: PhysicsPool) -> Registry {
        let clock_seed = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map(|d| d.as_nanos() as u64)
            .unwrap_or(0);
        Registry {
            worlds: Mutex::new(HashMap::new()),
            max_worlds,
            next_id: AtomicU64::new(1),
            pool,
            clock_seed,
        }
    }

    /// How many worlds exist now.
    pub fn world_count(&self) -> usize {
        self.worlds.lock().expect("registry lock").len()
    }

    /// Destroys the worlds no stream has joined for `timeout`; returns how many.
    pub fn destroy_idle(&self, timeout: Duration) -> usize {
        let mut w = self.worlds.lock().expect("registry lock");
        let before = w.len();
        w.retain(|_, s| s.joined || s.idle_since.elapsed() < timeout);
        before - w.len()
    }

    fn create(&self, settings: &HashMap<String, Tensor>) -> Result<String, RpcError> {
        let parsed = WorldSettings::parse(settings)?;
        let id = self.next_id.fetch_add(1, Ordering::Relaxed);
        let mut w = self.worlds.lock().expect("registry lock");
        if w.len() >= self.max_worlds {
            return Err(RpcError::new(
                Code::ResourceExhausted,
                format!(
                    "the server holds its maximum of {} worlds (--max-worlds); destroy one first",
                    self.max_worlds
                ),
            ));
        }
        let name = format!("world-{id}");
        // The lane with the fewest worlds (the lowest of equals).
        let mut load = vec![0usize; self.pool.lanes()];
        for s in w.values() {
            load[s.world.lane] += 1;
        }
        let lane = (0..load.len()).min_by_key(|&i| load[i]).unwrap_or(0);
        let world = World::new(
            parsed,
            self.clock_seed ^ id.wrapping_mul(0x9e37_79b9_7f4a_7c15),
        );
        w.insert(
            name.clone(),
            Slot {
                world: WorldHandle {
                    world: Arc::new(Mutex::new(world)),
                    lane,
                },
                joined: false,
                idle_since: Instant::now(),
            },
        );
        Ok(name)
    }

    fn not_found(name: &str) -> RpcError {
        RpcError::new(Code::NotFound, format!("no world named {name:?}"))
    }

    fn world(&self, name: &str) -> Result<WorldHandle, RpcError> {
        let w = self.worlds.lock().expect("registry lock");
        w.get(name)
            .map(|s| s.world.clone())
            .ok_or_else(|| Self::not_found(name))
    }

    fn join(&self, name: &str) -> Result<WorldHandle, RpcError> {
        let mut w = self.worlds.lock().expect("registry lock");
        let slot = w.get_mut(name).ok_or_else(|| Self::not_found(name))?;
        if slot.joined {
            return Err(RpcError::precondition(format!(
                "world {name:?} is already joined by a stream; one stream may join a world at a time"
            )));
        }
        slot.joined = true;
        Ok(slot.world.clone())
    }

    fn leave(&self, name: &str) {
        if let Some(s) = self.worlds.lock().expect("registry lock").get_mut(name) {
            s.joined = false;
            s.idle_since = Instant::now();
        }
    }

    fn destroy(&self, name: &str) -> Result<(), RpcError> {
        let mut w = self.worlds.lock().expect("registry lock");
        match w.get(name) {
            None => Err(Self::not_found(name)),
            Some(s) if s.joined => Err(RpcError::precondition(format!(
                "world {name:?} is joined by a stream; it must leave before the world is destroyed"
            ))),
            Some(_) => {
                w.remove(name);
                Ok(())
            }
        }
    }

    fn drop_world(&self, name: &str) {
        self.worlds.lock().expect("registry lock").remove(name);
    }

    /// Runs `f` on physics lane `lane` and waits for it without blocking the runtime; a panic
    /// in it becomes INTERNAL.
    async fn simulate<T: Send + 'static>(
        &self,
        lane: usize,
        f: impl FnOnce() -> Result<T, RpcError> + Send + 'static,
    ) -> Result<T, RpcError> {
        let (tx, rx) = oneshot::channel();
        self.pool.spawn(lane, move || {
            let r = catch_unwind(AssertUnwindSafe(f)).map_err(|p| {
                let msg = p
                    .downcast_ref::<&str>()
                    .map(|s| s.to_string())
                    .or_else(|| p.downcast_ref::<String>().cloned())
                    .unwrap_or_else(|| "unknown panic".into());
                RpcError::new(
                    Code::Internal,
                    format!("internal error in the world (a bug, please report it): {msg}; the world was dropped"),
                )
            });
            let _ = tx.send(r);
        });
        match rx.await {
            Ok(Ok(r)) => r,
            Ok(Err(panic)) => Err(panic),
            Err(_) => Err(RpcError::new(
                Code::Internal,
                "the physics pool dropped the request",
            )),
        }
    }
}

/// A stream's state: the world it has joined.
#[derive(Default)]
struct Session {
    joined: Option<(String, WorldHandle)>,
}

/// The gRPC service over a [`Registry`].
pub struct EnvironmentService {
    registry: Arc<Registry>,
}

impl EnvironmentService {
    /// The service of `registry`.
    pub fn new(registry: Arc<Registry>) -> EnvironmentService {
        EnvironmentService { registry }
    }
}

fn lock_world(w: &Mutex<World>) -> Result<std::sync::MutexGuard<'_, World>, RpcError> {
    w.lock().map_err(|_| {
        RpcError::new(
            Code::Internal,
            "the world was left broken by an earlier internal error",
        )
    })
}

/// Answers one request of a stream.
async fn handle(reg: &Arc<Registry>, session: &mut Session, req: EnvironmentRequest) -> Resp {
    let result: Result<Resp, RpcError> = match req.payload {
        None => Err(RpcError::invalid("empty request: no payload")),
        Some(Req::CreateWorld(r)) => reg
            .create(&r.settings)
            .map(|world_name| Resp::CreateWorld(CreateWorldResponse { world_name })),
        Some(Req::JoinWorld(r)) => join(reg, session, r),
        Some(Req::Step(r)) => match &session.joined {
            None => Err(RpcError::precondition(
                "step before JoinWorld: join a world first",
            )),
            Some((name, h)) => {
                let (name, world) = (name.clone(), h.world.clone());
                let out = reg
                    .simulate(h.lane, move || {
                        lock_world(&world)?.step(&r.actions, &r.requested_observations)
                    })
                    .await;
                if matches!(&out, Err(e) if e.code == Code::Internal) {
                    reg.drop_world(&name);
                    session.joined = None;
                }
                out.map(Resp::Step)
            }
        },
        Some(Req::Reset(r)) => match &session.joined {
            None => Err(RpcError::precondition(
                "reset before JoinWorld: join a world first",
            )),
            Some((_, h)) => {
                let world = h.world.clone();
                reg.simulate(h.lane, move || {
                    let mut w = lock_world(&world)?;
                    w.reset(&r.settings).map(|()| w.version())
                })
                .await
                .map(|version| {
                    Resp::Reset(ResetResponse {
                        specs: Some(specs::specs(version)),
                    })
                })
            }
        },
        Some(Req::ResetWorld(r)) => match reg.world(&r.world_name) {
            Err(e) => Err(e),
            Ok(h) => reg
                .simulate(h.lane, move || lock_world(&h.world)?.reset(&r.settings))
                .await
                .map(|()| Resp::ResetWorld(ResetWorldResponse {})),
        },
        Some(Req::LeaveWorld(_)) => {
            if let Some((name, _)) = session.joined.take() {
                reg.leave(&name);
            }
            Ok(Resp::LeaveWorld(LeaveWorldResponse {}))
        }
        Some(Req::DestroyWorld(r)) => reg
            .destroy(&r.world_name)
            .map(|()| Resp::DestroyWorld(DestroyWorldResponse {})),
        Some(Req::Extension(a)) => Err(RpcError::new(
            Code::Unimplemented,
            format!("this server has no extensions (got {:?})", a.type_url),
        )),
    };
    result.unwrap_or_else(|e| Resp::Error(e.to_status()))
}

fn join(reg: &Registry, session: &mut Session, r: JoinWorldRequest) -> Result<Resp, RpcError> {
    if let Some((name, _)) = &session.joined {
        return Err(RpcError::precondition(format!(
            "this stream has already joined world {name:?}; leave it first"
        )));
    }
    if let Some(k) = r.settings.keys().next() {
        return Err(RpcError::invalid(format!(
            "unknown join setting {k:?}; JoinWorld takes no settings (give them to CreateWorld or Reset)"
        )));
    }
    let world = reg.join(&r.world_name)?;
    let version = match world.world.lock() {
        Ok(mut w) => {
            w.joined();
            w.version()
        }
        Err(_) => {
            reg.leave(&r.world_name);
            return Err(RpcError::new(Code::Internal, "the world is broken"));
        }
    };
    session.joined = Some((r.world_name, world));
    Ok(Resp::JoinWorld(JoinWorldResponse {
        specs: Some(specs::specs(version)),
    }))
}

type ResponseStream = Pin<Box<dyn Stream<Item = Result<EnvironmentResponse, Status>> + Send>>;

#[tonic::async_trait]
impl Environment for EnvironmentService {
    type ProcessStream = ResponseStream;

    async fn process(
        &self,
        request: Request<Streaming<EnvironmentRequest>>,
    ) -> Result<Response<Self::ProcessStream>, Status> {
        let mut inbound = request.into_inner();
        let reg = self.registry.clone();
        let (tx, rx) = mpsc::channel(4);
        tokio::spawn(async move {
            let mut session = Session::default();
            while let Some(msg) = inbound.next().await {
                let out = match msg {
                    Ok(req) => Ok(EnvironmentResponse {
                        payload: Some(handle(&reg, &mut session, req).await),
                    }),
                    // A transport error (a message over the size limit, a broken stream) ends
                    // the stream with its status; tonic's OUT_OF_RANGE for an over-size message
                    // is gRPC's RESOURCE_EXHAUSTED (what grpc's own servers answer).
                    Err(status)
                        if status.code() == Code::OutOfRange
                            && status.message().contains("message length too large") =>
                    {
                        Err(Status::resource_exhausted(format!(
                            "{} (--max-message-bytes)",
                            status.message()
                        )))
                    }
                    Err(status) => Err(status),
                };
                let end = out.is_err();
                if tx.send(out).await.is_err() || end {
                    break;
                }
            }
            // The stream is gone (closed, killed or failed): leave its world.
            if let Some((name, _)) = session.joined.take() {
                reg.leave(&name);
            }
        });
        Ok(Response::new(Box::pin(ReceiverStream::new(rx))))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn registry(max: usize) -> Arc<Registry> {
        Arc::new(Registry::new(max, PhysicsPool::new(1).unwrap()))
    }

    #[test]
    fn a_panic_in_a_world_is_internal_and_the_pool_goes_on() {
        let reg = registry(2);
        let rt = tokio::runtime::Builder::new_current_thread()
            .build()
            .unwrap();
        let e = rt
            .block_on(reg.simulate(0, || -> Result<(), RpcError> { panic!("boom") }))
            .unwrap_err();
        assert_eq!(e.code, Code::Internal);
        assert!(e.message.contains("boom"), "{}", e.message);
        assert_eq!(rt.block_on(reg.simulate(0, || Ok(7))).unwrap(), 7);
    }

    #[test]
    fn worlds_are_limited_named_uniquely_and_destroyed_when_idle() {
        let reg = registry(2);
        let a = reg.create(&HashMap::new()).unwrap();
        let b = reg.create(&HashMap::new()).unwrap();
        assert_ne!(a, b);
        assert_eq!(
            reg.create(&HashMap::new()).unwrap_err().code,
            Code::ResourceExhausted
        );
        reg.join(&a).unwrap();
        assert_eq!(reg.join(&a).err().unwrap().code, Code::FailedPrecondition);
        assert_eq!(reg.destroy(&a).unwrap_err().code, Code::FailedPrecondition);
        assert_eq!(
            reg.destroy_idle(Duration::ZERO),
            1,
            "only the unjoined world goes"
        );
        reg.leave(&a);
        assert_eq!(reg.destroy_idle(Duration::ZERO), 1);
        assert_eq!(reg.world_count(), 0);
        assert_eq!(reg.destroy("nope").unwrap_err().code, Code::NotFound);
    }
}
