//! The specs a world sends at JoinWorld and Reset: the action and the observations, by uid.
//!
//! | uid | name | dtype, shape | bounds | what |
//! |---|---|---|---|---|
//! | action 1 | `action` | float32 `[18]` | [-1, 1] | `HexCPG-v0`'s action: the 18 CPG parameters, mapped affinely |
//! | 1 | `observation` | float32 `[29]` (`[30]` with the world setting `version` 1 or 3) | [-`OBS_BOUND`, `OBS_BOUND`] | `HexCPG-v0`/`-v2`'s observation (names: `OBS_NAMES`), or `HexCPG-v1`/`-v3`'s (the obstacle ahead `H` appended) |
//! | 2 | `reward` | float64 `[]` | | the step's reward (0 on a sequence's first step) |
//! | 3.. | `info/...` | see [`OBSERVATIONS`] | | the in-process env's `info` entries |
//!
//! The discount is the state's, as dm_env_rpc defines it: 0 after a TERMINATED step, 1
//! otherwise (dm_env_rpc's `DmEnvAdaptor` derives it so). There is no `discount` observation:
//! the adaptor would report it on a sequence's first step too, which dm_env forbids.

use hexcpg_env::obs_layout::OBS_DIM_V1;
use hexcpg_env::{OBS_BOUND, OBS_DIM};

use crate::proto::tensor_spec::{value::Payload as Bound, Value as BoundValue};
use crate::proto::{tensor, ActionObservationSpecs, DataType, TensorSpec};

/// The uid of the one action, `action`.
pub const ACTION: u64 = 1;

/// The observations a client may request: `(uid, name, dtype, shape)`.
pub const OBSERVATIONS: [(u64, &str, DataType, &[i32]); 17] = [
    (1, "observation", DataType::Float, &[OBS_DIM as i32]),
    (2, "reward", DataType::Double, &[]),
    (3, "info/params", DataType::Double, &[18]),
    (4, "info/fall_cause", DataType::String, &[]),
    (5, "info/fell", DataType::Bool, &[]),
    (6, "info/reached_goal", DataType::Bool, &[]),
    (7, "info/progress", DataType::Double, &[]),
    (8, "info/cross_track", DataType::Double, &[]),
    (9, "info/reward_line_integral", DataType::Double, &[]),
    (10, "info/pose", DataType::Double, &[6]),
    (11, "info/sim_time", DataType::Double, &[]),
    (12, "info/physics_steps", DataType::Uint64, &[]),
    (13, "info/ik_clamps", DataType::Uint64, &[]),
    (14, "info/max_joint_error", DataType::Double, &[]),
    (15, "info/roughness", DataType::Double, &[]),
    (16, "info/curvature_cmd", DataType::Double, &[]),
    (17, "info/episode_seed", DataType::Uint64, &[]),
];

/// Whether `uid` is an observation's.
pub fn is_observation(uid: u64) -> bool {
    OBSERVATIONS.iter().any(|o| o.0 == uid)
}

fn float_bound(x: f32) -> Option<BoundValue> {
    Some(BoundValue {
        payload: Some(Bound::Floats(tensor::FloatArray { array: vec![x] })),
    })
}

/// The specs of a world whose observation is `HexCPG-v<version>`'s (the only setting they
/// depend on).
pub fn specs(version: u32) -> ActionObservationSpecs {
    let mut s = ActionObservationSpecs::default();
    s.actions.insert(
        ACTION,
        TensorSpec {
            name: "action".into(),
            shape: vec![18],
            dtype: DataType::Float as i32,
            min: float_bound(-1.0),
            max: float_bound(1.0),
        },
    );
    for (uid, name, dtype, shape) in OBSERVATIONS {
        let shape: &[i32] = if uid == 1 && hexcpg_env::settings::obs_version(version) == 1 {
            &[OBS_DIM_V1 as i32]
        } else {
            shape
        };
        let (min, max) = match name {
            "observation" => (float_bound(-OBS_BOUND), float_bound(OBS_BOUND)),
            _ => (None, None),
        };
        s.observations.insert(
            uid,
            TensorSpec {
                name: name.into(),
                shape: shape.to_vec(),
                dtype: dtype as i32,
                min,
                max,
            },
        );
    }
    s
}
