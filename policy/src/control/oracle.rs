//! The oracle: a nearest-neighbour lookup in the GA dataset instead of inference.

use super::*;

/// The oracle: a nearest-neighbour lookup in the GA dataset.
///
/// Distance in `(E, B)` with each axis divided by the dataset's standard deviation (with the
/// descriptor [`TerrainDescriptor::ObstacleAhead`]: in `(H, B)`, a record's `H` being its
/// obstacle height); among the
/// records of the nearest record's GA run (same obstacle height, curvature, robot and mirror
/// flag: the individuals the GA kept for that situation) the fittest is returned. Only records
/// whose model features equal the observation's `M` are used (all records when none match).
///
/// Over a table dataset (every record carries a [`TableBin`], `hexcpg fit-table`) it plays
/// the table: the record whose bin holds the observation's `(H, |B|)`, through the table's
/// steering law ([`TableController`], the same code).
#[derive(Debug, Clone)]
pub struct OracleController<'a> {
    records: &'a [Record],
    scale: (f64, f64),
    descriptor: TerrainDescriptor,
    table: Option<TableController>,
}

impl<'a> OracleController<'a> {
    /// An oracle over a dataset (at least one record), on the roughness `E`.
    pub fn new(dataset: &'a Dataset) -> Result<Self, String> {
        OracleController::with_descriptor(dataset, TerrainDescriptor::Roughness)
    }

    /// An oracle over a dataset (at least one record) on the given terrain descriptor.
    pub fn with_descriptor(
        dataset: &'a Dataset,
        descriptor: TerrainDescriptor,
    ) -> Result<Self, String> {
        let r = &dataset.records;
        if r.is_empty() {
            return Err("the oracle needs a dataset with at least one record".into());
        }
        let table = match r.iter().filter(|x| x.table_bin.is_some()).count() {
            0 => None,
            n if n == r.len() => Some(TableController::of_records(r)?),
            n => {
                return Err(format!(
                    "the dataset mixes {n} table records with {} GA records",
                    r.len() - n
                ))
            }
        };
        let n = r.len() as f64;
        let sd = |f: &dyn Fn(&Record) -> f64| {
            let m = r.iter().map(f).sum::<f64>() / n;
            let v = r.iter().map(|x| (f(x) - m).powi(2)).sum::<f64>() / n;
            if v > 1e-18 {
                v.sqrt()
            } else {
                1.0
            }
        };
        Ok(OracleController {
            records: r,
            scale: (sd(&|x| descriptor.of_record(x)), sd(&|x| x.curvature)),
            descriptor,
            table,
        })
    }

    /// The record chosen for a context.
    pub fn lookup(&self, ctx: &Context) -> &'a Record {
        let any_match = self.records.iter().any(|r| r.model == ctx.model);
        let usable = |r: &&Record| !any_match || r.model == ctx.model;
        let dist = |r: &Record| {
            ((self.descriptor.of_record(r) - ctx.roughness) / self.scale.0).powi(2)
                + ((r.curvature - ctx.curvature) / self.scale.1).powi(2)
        };
        let nearest = self
            .records
            .iter()
            .filter(usable)
            .min_by(|a, b| dist(a).total_cmp(&dist(b)))
            .expect("at least one usable record");
        let same_run = |r: &&Record| {
            r.obstacle_height == nearest.obstacle_height
                && r.curvature == nearest.curvature
                && r.robot == nearest.robot
                && r.mirrored == nearest.mirrored
        };
        self.records
            .iter()
            .filter(usable)
            .filter(same_run)
            .max_by(|a, b| a.fitness.total_cmp(&b.fitness))
            .unwrap_or(nearest)
    }
}

impl Controller for OracleController<'_> {
    fn name(&self) -> &'static str {
        "oracle"
    }

    fn reset(&mut self) {}

    fn act_pgm(&mut self, obs: &Observation) -> PgmParams {
        if let Some(t) = &mut self.table {
            return t.decide(obs);
        }
        let ctx = Context {
            roughness: self.descriptor.of(obs),
            ..observation_context(obs)
        };
        self.lookup(&ctx).pgm
    }
}
