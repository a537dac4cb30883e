//! Training settings (`hexcpg train`'s flags) and the labels they choose for a record's
//! context.

use serde::{Deserialize, Serialize};

/// Training settings (`hexcpg train` flags); the defaults are the shipped model's. A field
/// missing from JSON reads as its default, as `{}` reads as [`TrainConfig::default`] (a model
/// file's stored settings read the labels of older files apart: [`TrainingReport::config`]).
///
/// [`TrainingReport::config`]: super::TrainingReport::config
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TrainConfig {
    /// Full-batch AdamW steps per factor. Default 3000.
    pub epochs: usize,
    /// Fraction of records held out, in `[0, 0.9]`. Default 0.2.
    pub holdout: f64,
    /// Seed of the split and the initial weights. Default 0.
    pub seed: u64,
    /// AdamW learning rate. Default 0.003.
    pub learning_rate: f64,
    /// AdamW decoupled weight decay. Default 0.0001.
    pub weight_decay: f64,
    /// Held-out loss evaluated every this many epochs (early stopping). Default 10.
    pub eval_every: usize,
    /// Which curvature of a record is its behaviour `B`. Default [`Behaviour::Realized`];
    /// [`Behaviour::Commanded`] is the paper's label.
    pub behaviour: Behaviour,
    /// Which roughness of a record is its terrain `E`. Default [`RoughnessLabel::HeightMean`];
    /// [`RoughnessLabel::Measured`] is the paper's label.
    pub roughness_label: RoughnessLabel,
    /// Which terrain descriptor is the context's terrain input: [`TerrainDescriptor::Roughness`]
    /// (`E`, labelled per `roughness_label`; the default and the paper's) or
    /// [`TerrainDescriptor::ObstacleAhead`] (`H`, labelled by the record's obstacle height;
    /// `roughness_label` is then unused). The controller reads the same descriptor from each
    /// observation.
    pub descriptor: TerrainDescriptor,
    /// Records whose fraction of fields with a fall exceeds this are left out, in `[0, 1]`
    /// (1 = keep every record): the fraction of the record's validation on unseen fields
    /// (`hexcpg validate`) when it has one, else the GA's own. Default 0: only gaits that
    /// never fell, as for the shipped model.
    pub max_fell_fraction: f64,
}

/// The curvature that labels a record's behaviour `B` in training.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Behaviour {
    /// The curvature the GA commanded (the paper's label).
    Commanded,
    /// The curvature the parameters realized (mean over the GA's fields): hindsight labels,
    /// so the PGM learns which parameters produce a curvature rather than which were asked for.
    Realized,
}

impl Behaviour {
    /// Parses `commanded` or `realized`.
    pub fn parse(s: &str) -> Result<Behaviour, String> {
        match s {
            "commanded" => Ok(Behaviour::Commanded),
            "realized" => Ok(Behaviour::Realized),
            other => Err(format!(
                "unknown behaviour {other:?}; allowed: commanded, realized"
            )),
        }
    }
}

/// The roughness that labels a record's terrain `E` in training.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum RoughnessLabel {
    /// The record's own measured `E`: the mean over its GA fields and control periods (the
    /// paper's label).
    Measured,
    /// The mean measured `E` of every record of the dataset with the record's obstacle height:
    /// one label per terrain instead of one per record, so the noise of a record's few fields
    /// and of its gait's path over them does not become a false link between `E` and the
    /// parameters.
    HeightMean,
}

/// The terrain descriptor a model conditions on: what labels a record in training and what
/// the controller reads from an observation.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum TerrainDescriptor {
    /// The paper's roughness `E`: the mean height within the roughness radius of the body
    /// (`Observation::roughness`, `HexCPG-v0`).
    #[default]
    Roughness,
    /// The obstacle ahead `H`: the tallest terrain in the footprint ahead of the body
    /// (`Observation::obstacle_ahead`, entry 29 of `HexCPG-v1`), labelled in training by the
    /// obstacle height of the record's GA run: the box the legs will meet, not its average
    /// with the free ground around it.
    ObstacleAhead,
}

impl TerrainDescriptor {
    /// Parses `roughness` or `obstacle-ahead`.
    pub fn parse(s: &str) -> Result<TerrainDescriptor, String> {
        match s {
            "roughness" => Ok(TerrainDescriptor::Roughness),
            "obstacle-ahead" => Ok(TerrainDescriptor::ObstacleAhead),
            other => Err(format!(
                "unknown descriptor {other:?}; allowed: roughness, obstacle-ahead"
            )),
        }
    }

    /// A GA record's descriptor: its roughness `E`, or its run's obstacle height as `H`.
    pub fn of_record(self, r: &crate::ga::dataset::Record) -> f64 {
        match self {
            TerrainDescriptor::Roughness => r.roughness,
            TerrainDescriptor::ObstacleAhead => r.obstacle_height,
        }
    }

    /// The descriptor's value in an observation.
    pub fn of(self, obs: &hexcpg_env::Observation) -> f64 {
        match self {
            TerrainDescriptor::Roughness => obs.roughness,
            TerrainDescriptor::ObstacleAhead => obs.obstacle_ahead,
        }
    }
}

impl RoughnessLabel {
    /// Parses `measured` or `height-mean`.
    pub fn parse(s: &str) -> Result<RoughnessLabel, String> {
        match s {
            "measured" => Ok(RoughnessLabel::Measured),
            "height-mean" => Ok(RoughnessLabel::HeightMean),
            other => Err(format!(
                "unknown roughness label {other:?}; allowed: measured, height-mean"
            )),
        }
    }
}

impl Default for TrainConfig {
    fn default() -> Self {
        TrainConfig {
            epochs: 3000,
            holdout: 0.2,
            seed: 0,
            learning_rate: 0.003,
            weight_decay: 1e-4,
            eval_every: 10,
            behaviour: Behaviour::Realized,
            roughness_label: RoughnessLabel::HeightMean,
            descriptor: TerrainDescriptor::Roughness,
            max_fell_fraction: 0.0,
        }
    }
}

impl TrainConfig {
    /// Checks the settings; the error names the field and its range.
    pub fn validate(&self) -> Result<(), String> {
        let chk = |name: &str, v: f64, lo: f64, hi: f64| {
            hexcpg_env::ConfigError::check_range(name, v, lo, hi).map_err(|e| e.to_string())
        };
        chk("epochs", self.epochs as f64, 1.0, 1e6)?;
        chk("holdout", self.holdout, 0.0, 0.9)?;
        chk("learning_rate", self.learning_rate, 1e-6, 1.0)?;
        chk("weight_decay", self.weight_decay, 0.0, 1.0)?;
        chk("eval_every", self.eval_every as f64, 1.0, 1e6)?;
        chk("max_fell_fraction", self.max_fell_fraction, 0.0, 1.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn train_config_defaults_are_the_shipped_labels_and_what_empty_json_reads() {
        let d = TrainConfig::default();
        assert_eq!(d.behaviour, Behaviour::Realized);
        assert_eq!(d.roughness_label, RoughnessLabel::HeightMean);
        let empty: TrainConfig = serde_json::from_str("{}").unwrap();
        assert_eq!(empty, d);
        let some: TrainConfig = serde_json::from_str(r#"{"epochs": 10}"#).unwrap();
        assert_eq!(some, TrainConfig { epochs: 10, ..d });
        let back: TrainConfig = serde_json::from_str(&serde_json::to_string(&d).unwrap()).unwrap();
        assert_eq!(back, d);
    }

    #[test]
    fn labels_parse_their_flag_values() {
        assert_eq!(Behaviour::parse("realized"), Ok(Behaviour::Realized));
        assert_eq!(Behaviour::parse("commanded"), Ok(Behaviour::Commanded));
        let e = Behaviour::parse("wanted").unwrap_err();
        assert!(e.contains("commanded, realized"), "{e}");
        assert_eq!(
            RoughnessLabel::parse("measured"),
            Ok(RoughnessLabel::Measured)
        );
        assert_eq!(
            RoughnessLabel::parse("height-mean"),
            Ok(RoughnessLabel::HeightMean)
        );
        let e = RoughnessLabel::parse("mean").unwrap_err();
        assert!(e.contains("measured, height-mean"), "{e}");
        assert_eq!(
            TerrainDescriptor::parse("obstacle-ahead"),
            Ok(TerrainDescriptor::ObstacleAhead)
        );
        assert_eq!(
            TerrainDescriptor::parse("roughness"),
            Ok(TerrainDescriptor::Roughness)
        );
        let e = TerrainDescriptor::parse("max").unwrap_err();
        assert!(e.contains("roughness, obstacle-ahead"), "{e}");
    }
}
