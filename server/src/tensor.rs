//! dm_env_rpc tensors: packing the env's values, and unpacking (with the protocol's rules for
//! broadcasting and a `-1` dimension) and checking what clients send.

use serde_json::Value;

use crate::error::RpcError;
use crate::proto::tensor::{self, Payload};
use crate::proto::{DataType, Tensor};

/// The element type and element count of a tensor's payload (`INVALID_DATA_TYPE`, 0 when it
/// has none).
pub fn payload_info(t: &Tensor) -> (DataType, usize) {
    match &t.payload {
        None => (DataType::InvalidDataType, 0),
        Some(Payload::Floats(a)) => (DataType::Float, a.array.len()),
        Some(Payload::Doubles(a)) => (DataType::Double, a.array.len()),
        Some(Payload::Int8s(a)) => (DataType::Int8, a.array.len()),
        Some(Payload::Int32s(a)) => (DataType::Int32, a.array.len()),
        Some(Payload::Int64s(a)) => (DataType::Int64, a.array.len()),
        Some(Payload::Uint8s(a)) => (DataType::Uint8, a.array.len()),
        Some(Payload::Uint32s(a)) => (DataType::Uint32, a.array.len()),
        Some(Payload::Uint64s(a)) => (DataType::Uint64, a.array.len()),
        Some(Payload::Bools(a)) => (DataType::Bool, a.array.len()),
        Some(Payload::Strings(a)) => (DataType::String, a.array.len()),
        Some(Payload::Protos(a)) => (DataType::Proto, a.array.len()),
    }
}

/// The shape of `t` with a `-1` dimension inferred, and whether its one element is broadcast
/// over that shape; `what` names the tensor in the message of a shape that does not fit.
pub fn resolved_shape(t: &Tensor, what: &str) -> Result<(Vec<usize>, bool), RpcError> {
    let (_, n) = payload_info(t);
    let variable = t.shape.iter().filter(|&&d| d == -1).count();
    if variable > 1 {
        return Err(RpcError::invalid(format!(
            "{what}: shape {:?} has more than one variable (-1) dimension",
            t.shape
        )));
    }
    if let Some(d) = t.shape.iter().find(|&&d| d < -1) {
        return Err(RpcError::invalid(format!(
            "{what}: shape {:?} has a negative dimension {d}",
            t.shape
        )));
    }
    let known: usize = t
        .shape
        .iter()
        .filter(|&&d| d >= 0)
        .map(|&d| d as usize)
        .product();
    if variable == 1 {
        if known == 0 || n % known != 0 {
            return Err(RpcError::invalid(format!(
                "{what}: {n} values do not fill shape {:?}",
                t.shape
            )));
        }
        let shape = t
            .shape
            .iter()
            .map(|&d| if d == -1 { n / known } else { d as usize })
            .collect();
        return Ok((shape, false));
    }
    let shape: Vec<usize> = t.shape.iter().map(|&d| d as usize).collect();
    if n == known {
        Ok((shape, false))
    } else if n == 1 {
        Ok((shape, true))
    } else {
        Err(RpcError::invalid(format!(
            "{what}: {n} values do not fill shape {:?}",
            t.shape
        )))
    }
}

/// The `n` float32 values of a float tensor of shape `[n]` (one value broadcast, or `[-1]`),
/// as float64; `what` names it in errors.
pub fn float_vector(t: &Tensor, n: usize, what: &str) -> Result<Vec<f64>, RpcError> {
    let (dtype, _) = payload_info(t);
    let Some(Payload::Floats(a)) = &t.payload else {
        return Err(RpcError::invalid(format!(
            "{what} must be float32 (FLOAT), got {}",
            dtype.as_str_name()
        )));
    };
    let (shape, broadcast) = resolved_shape(t, what)?;
    if shape != [n] {
        return Err(RpcError::invalid(format!(
            "{what} must have shape [{n}], got {:?}",
            t.shape
        )));
    }
    Ok(if broadcast {
        vec![a.array[0] as f64; n]
    } else {
        a.array.iter().map(|&x| x as f64).collect()
    })
}

/// A setting's value as JSON: a scalar (a number, string or bool), a 1-D list or a list of
/// rows (2-D); `name` names the setting in errors.
pub fn setting_value(name: &str, t: &Tensor) -> Result<Value, RpcError> {
    let what = format!("setting {name:?}");
    let (shape, broadcast) = resolved_shape(t, &what)?;
    let values: Vec<Value> = match &t.payload {
        None => {
            return Err(RpcError::invalid(format!("{what} has no value")));
        }
        Some(Payload::Floats(a)) => a.array.iter().map(|&x| f64_value(x as f64)).collect(),
        Some(Payload::Doubles(a)) => a.array.iter().map(|&x| f64_value(x)).collect(),
        Some(Payload::Int8s(a)) => a.array.iter().map(|&x| Value::from(x as i8)).collect(),
        Some(Payload::Int32s(a)) => a.array.iter().map(|&x| Value::from(x)).collect(),
        Some(Payload::Int64s(a)) => a.array.iter().map(|&x| Value::from(x)).collect(),
        Some(Payload::Uint8s(a)) => a.array.iter().map(|&x| Value::from(x)).collect(),
        Some(Payload::Uint32s(a)) => a.array.iter().map(|&x| Value::from(x)).collect(),
        Some(Payload::Uint64s(a)) => a.array.iter().map(|&x| Value::from(x)).collect(),
        Some(Payload::Bools(a)) => a.array.iter().map(|&x| Value::from(x)).collect(),
        Some(Payload::Strings(a)) => a.array.iter().map(|x| Value::from(x.as_str())).collect(),
        Some(Payload::Protos(_)) => {
            return Err(RpcError::invalid(format!(
                "{what} must be a number, string or bool tensor, got PROTO"
            )));
        }
    };
    let count: usize = shape.iter().product();
    let values = if broadcast {
        vec![values[0].clone(); count]
    } else {
        values
    };
    match shape.len() {
        0 => Ok(values.into_iter().next().expect("a scalar has one value")),
        _ if count == 1 && shape.len() == 1 => Ok(values.into_iter().next().expect("one value")),
        1 => Ok(Value::Array(values)),
        2 => Ok(Value::Array(
            values
                .chunks(shape[1].max(1))
                .map(|r| Value::Array(r.to_vec()))
                .collect(),
        )),
        _ => Err(RpcError::invalid(format!(
            "{what} must be a scalar, a list or a list of rows, got shape {:?}",
            t.shape
        ))),
    }
}

/// A float64 as JSON (NaN and infinities become a string, which every numeric setting
/// rejects, naming itself).
fn f64_value(x: f64) -> Value {
    serde_json::Number::from_f64(x)
        .map(Value::Number)
        .unwrap_or_else(|| Value::from(format!("{x}")))
}

/// A float32 tensor of `shape`.
pub fn floats(array: Vec<f32>, shape: &[i32]) -> Tensor {
    Tensor {
        payload: Some(Payload::Floats(tensor::FloatArray { array })),
        shape: shape.to_vec(),
    }
}

/// A float64 tensor of `shape`.
pub fn doubles(array: Vec<f64>, shape: &[i32]) -> Tensor {
    Tensor {
        payload: Some(Payload::Doubles(tensor::DoubleArray { array })),
        shape: shape.to_vec(),
    }
}

/// A float64 scalar.
pub fn double(x: f64) -> Tensor {
    doubles(vec![x], &[])
}

/// A bool scalar.
pub fn boolean(x: bool) -> Tensor {
    Tensor {
        payload: Some(Payload::Bools(tensor::BoolArray { array: vec![x] })),
        shape: vec![],
    }
}

/// A string scalar.
pub fn string(x: &str) -> Tensor {
    Tensor {
        payload: Some(Payload::Strings(tensor::StringArray {
            array: vec![x.to_string()],
        })),
        shape: vec![],
    }
}

/// A uint64 scalar.
pub fn uint64(x: u64) -> Tensor {
    Tensor {
        payload: Some(Payload::Uint64s(tensor::Uint64Array { array: vec![x] })),
        shape: vec![],
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shapes_follow_the_protocol() {
        let t = floats(vec![0.5], &[18]);
        assert_eq!(resolved_shape(&t, "a").unwrap(), (vec![18], true));
        let t = floats(vec![0.0; 18], &[-1]);
        assert_eq!(resolved_shape(&t, "a").unwrap(), (vec![18], false));
        let t = floats(vec![0.0; 18], &[-1, -1]);
        assert!(resolved_shape(&t, "a").is_err());
        let t = floats(vec![0.0; 18], &[18, 1, 1]);
        assert_eq!(resolved_shape(&t, "a").unwrap().0, vec![18, 1, 1]);
        assert!(float_vector(&t, 18, "a").is_err());
        assert!(float_vector(&doubles(vec![0.0; 18], &[18]), 18, "a")
            .unwrap_err()
            .message
            .contains("float32"));
        assert_eq!(
            float_vector(&floats(vec![0.25], &[18]), 18, "a").unwrap(),
            vec![0.25; 18]
        );
    }

    #[test]
    fn settings_become_json() {
        assert_eq!(setting_value("x", &double(0.5)).unwrap(), Value::from(0.5));
        assert_eq!(
            setting_value("x", &string("flat")).unwrap(),
            Value::from("flat")
        );
        let rows = setting_value("p", &doubles(vec![0.0, 1.0, 2.0, 3.0], &[2, 2])).unwrap();
        assert_eq!(rows, serde_json::json!([[0.0, 1.0], [2.0, 3.0]]));
        assert!(setting_value("x", &doubles(vec![f64::NAN], &[]))
            .unwrap()
            .is_string());
    }
}
