//! Reading CPG parameters from JSON: either the 9 PGM parameters
//! `{"a1":..,"a2":..,"b":..,"h":..,"k":[5 values]}` or the 18 CPG parameters `{"cpg":[18 values]}`.

use hexcpg_env::params::{CpgParams, PgmParams};
use hexcpg_env::ConfigError;
use serde_json::Value;

/// Parameters as read from a file: the 18-vector always, and the 9 PGM parameters when given.
#[derive(Debug, Clone, PartialEq)]
pub struct ParamsFile {
    /// The 18 CPG parameters.
    pub cpg: CpgParams,
    /// The 9 PGM parameters, if the file used that form.
    pub pgm: Option<PgmParams>,
}

fn number(v: &Value, field: &str) -> Result<f64, ConfigError> {
    v.as_f64()
        .ok_or_else(|| ConfigError::invalid(field, format!("must be a number, got {v}")))
}

fn numbers(v: &Value, field: &str, n: usize) -> Result<Vec<f64>, ConfigError> {
    let arr = v
        .as_array()
        .ok_or_else(|| ConfigError::invalid(field, format!("must be a list of {n} numbers")))?;
    if arr.len() != n {
        return Err(ConfigError::invalid(
            field,
            format!("must hold {n} numbers, got {}", arr.len()),
        ));
    }
    arr.iter()
        .enumerate()
        .map(|(i, x)| number(x, &format!("{field}[{i}]")))
        .collect()
}

/// Parses parameter JSON text; every error names the field and its allowed range.
pub fn parse_params(text: &str) -> Result<ParamsFile, ConfigError> {
    let v: Value = serde_json::from_str(text)
        .map_err(|e| ConfigError::invalid("params", format!("not valid JSON: {e}")))?;
    let obj = v
        .as_object()
        .ok_or_else(|| ConfigError::invalid("params", "must be a JSON object"))?;
    if let Some(cpg) = obj.get("cpg") {
        if let Some(extra) = obj.keys().find(|k| *k != "cpg") {
            return Err(ConfigError::invalid(
                extra,
                "unknown key next to \"cpg\"; allowed: cpg",
            ));
        }
        let vals = numbers(cpg, "cpg", 18)?;
        let p = CpgParams::from_slice(&vals).map_err(|e| prefix("cpg.", e))?;
        return Ok(ParamsFile { cpg: p, pgm: None });
    }
    const KEYS: [&str; 5] = ["a1", "a2", "b", "h", "k"];
    if let Some(extra) = obj.keys().find(|k| !KEYS.contains(&k.as_str())) {
        return Err(ConfigError::invalid(
            extra,
            "unknown key; allowed: a1, a2, b, h, k (or cpg alone)",
        ));
    }
    let get = |k: &str| {
        obj.get(k)
            .ok_or_else(|| ConfigError::invalid(k, "missing (PGM form needs a1, a2, b, h, k)"))
    };
    let k = numbers(get("k")?, "k", 5)?;
    let p = PgmParams {
        a1: number(get("a1")?, "a1")?,
        a2: number(get("a2")?, "a2")?,
        b: number(get("b")?, "b")?,
        h: number(get("h")?, "h")?,
        k: [k[0], k[1], k[2], k[3], k[4]],
    };
    p.validate()?;
    Ok(ParamsFile {
        cpg: p.expand(),
        pgm: Some(p),
    })
}

fn prefix(pre: &str, e: ConfigError) -> ConfigError {
    match e {
        ConfigError::OutOfRange {
            field,
            value,
            allowed,
        } => ConfigError::OutOfRange {
            field: format!("{pre}{field}"),
            value,
            allowed,
        },
        ConfigError::NotFinite { field, value } => ConfigError::NotFinite {
            field: format!("{pre}{field}"),
            value,
        },
        ConfigError::Invalid { field, message } => ConfigError::Invalid {
            field: format!("{pre}{field}"),
            message,
        },
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn both_forms_parse_and_bad_values_name_the_field() {
        let p =
            parse_params(r#"{"a1":0.1,"a2":0.05,"b":0.06,"h":0.2,"k":[3.14,3.14,3.14,3.14,3.14]}"#)
                .unwrap();
        assert_eq!(p.cpg.a, [0.1, 0.1, 0.1, 0.05, 0.05, 0.05]);
        let v: Vec<String> = p.cpg.to_vec().iter().map(|x| x.to_string()).collect();
        let q = parse_params(&format!("{{\"cpg\":[{}]}}", v.join(","))).unwrap();
        assert_eq!(q.cpg, p.cpg);
        let e = parse_params(r#"{"a1":0.5,"a2":0.05,"b":0.06,"h":0.2,"k":[1,1,1,1,1]}"#)
            .unwrap_err()
            .to_string();
        assert!(e.contains("a1 = 0.5") && e.contains("[0.01, 0.15]"), "{e}");
        let e = parse_params(r#"{"a1":0.1,"a2":0.05,"b":0.06,"h":0.2,"k":[1,1,1,1]}"#)
            .unwrap_err()
            .to_string();
        assert!(e.contains("k") && e.contains("5 numbers"), "{e}");
        let e = parse_params(r#"{"a1":0.1,"a2":0.05,"b":0.06,"h":0.2,"k":[1,1,1,1,1],"x":1}"#)
            .unwrap_err()
            .to_string();
        assert!(e.starts_with("x:"), "{e}");
        let e = parse_params(r#"{"cpg":[0.1]}"#).unwrap_err().to_string();
        assert!(e.contains("18 numbers"), "{e}");
        let mut vals = vec!["0.05"; 18];
        vals[17] = "0.5";
        let e = parse_params(&format!("{{\"cpg\":[{}]}}", vals.join(",")))
            .unwrap_err()
            .to_string();
        assert!(e.contains("cpg.h = 0.5"), "{e}");
        assert!(parse_params("not json").is_err());
    }
}
