//! Training settings (`hexcpg train`'s flags) and the labels they choose for a record's
//! context.

use serde::{Deserialize, Serialize};

/// Training settings (`hexcpg train` flags). A missing field reads as its default, so model
/// files written before a setting existed still load.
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
    /// Which curvature of a record is its behaviour `B`. Default [`Behaviour::Realized`]: on
    /// the shipped dataset it lowered the course's mean cross-track error from 0.24 to 0.15 m
    /// (seed 0), 0.18 to 0.12 m (seed 1) and 0.28 to 0.17 m (seed 7, 30 runs a path) at about
    /// the same successes and kept flat terrain at 0.04-0.06 m, each with one training seed
    /// (the spread between training seeds is larger: README, "The PGM controller");
    /// [`Behaviour::Commanded`] is the paper's label. A file without the field was written before it existed, with
    /// commanded labels, and reads so.
    #[serde(default = "Behaviour::commanded")]
    pub behaviour: Behaviour,
    /// Which roughness of a record is its terrain `E`. Default
    /// [`RoughnessLabel::HeightMean`]. A file without the field was written before it
    /// existed, with measured labels, and reads so.
    #[serde(default = "RoughnessLabel::measured")]
    pub roughness_label: RoughnessLabel,
    /// Records whose fraction of fields with a fall exceeds this are left out, in `[0, 1]`
    /// (1 = keep every record): the fraction of the record's validation on unseen fields
    /// (`hexcpg validate`) when it has one, else the GA's own. Default 0: only gaits that
    /// never fell, as for the shipped model (chosen with commanded labels on the course,
    /// selection seed 1: 24 successes of 30, against 20 with 0.25).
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
    /// [`Behaviour::Commanded`] (the value a file without the field reads as).
    pub fn commanded() -> Behaviour {
        Behaviour::Commanded
    }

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
    /// and of its gait's path over them (records of the 0.10 m fields range 0.0060-0.0100)
    /// does not become a false link between `E` and the parameters (in the shipped dataset
    /// only the 0.10 m runs with `c = +-1` measured `E` above 0.0086, so a high `E` meant
    /// "walk a circle").
    HeightMean,
}

impl RoughnessLabel {
    /// [`RoughnessLabel::Measured`] (the value a file without the field reads as).
    pub fn measured() -> RoughnessLabel {
        RoughnessLabel::Measured
    }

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
            max_fell_fraction: 0.0,
        }
    }
}

impl TrainConfig {
    /// Checks the settings; the error names the field and its range.
    pub fn validate(&self) -> Result<(), String> {
        let chk = |name: &str, v: f64, lo: f64, hi: f64| {
            if !(v.is_finite() && v >= lo && v <= hi) {
                Err(format!("{name} = {v} is out of range [{lo}, {hi}]"))
            } else {
                Ok(())
            }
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
    fn train_config_defaults_to_realized_labels_but_old_files_read_commanded() {
        assert_eq!(TrainConfig::default().behaviour, Behaviour::Realized);
        // A model file written before `behaviour` existed was trained on commanded labels.
        let old: TrainConfig = serde_json::from_str(r#"{"epochs": 10}"#).unwrap();
        assert_eq!(old.behaviour, Behaviour::Commanded);
        assert_eq!(old.epochs, 10);
        let new: TrainConfig = serde_json::from_str(r#"{"behaviour": "realized"}"#).unwrap();
        assert_eq!(new.behaviour, Behaviour::Realized);
    }

    #[test]
    fn train_config_defaults_to_height_mean_roughness_but_old_files_read_measured() {
        assert_eq!(
            TrainConfig::default().roughness_label,
            RoughnessLabel::HeightMean
        );
        let old: TrainConfig = serde_json::from_str(r#"{"epochs": 10}"#).unwrap();
        assert_eq!(old.roughness_label, RoughnessLabel::Measured);
        let new: TrainConfig =
            serde_json::from_str(r#"{"roughness_label": "height-mean"}"#).unwrap();
        assert_eq!(new.roughness_label, RoughnessLabel::HeightMean);
        assert_eq!(
            RoughnessLabel::parse("measured"),
            Ok(RoughnessLabel::Measured)
        );
        let e = RoughnessLabel::parse("mean").unwrap_err();
        assert!(e.contains("measured, height-mean"), "{e}");
    }
}
