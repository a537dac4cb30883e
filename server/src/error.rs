//! The server's in-band errors: a `google.rpc.Status` with a gRPC code and a message that names
//! the field and what is allowed.

use tonic::Code;

/// An error answered in-band (`EnvironmentResponse.error`); the stream goes on.
#[derive(Debug, Clone, PartialEq)]
pub struct RpcError {
    /// The gRPC status code (INVALID_ARGUMENT, NOT_FOUND, FAILED_PRECONDITION, ...).
    pub code: Code,
    /// What is wrong, naming the setting, action or observation and its allowed values.
    pub message: String,
}

impl RpcError {
    /// An error with `code` and `message`.
    pub fn new(code: Code, message: impl Into<String>) -> RpcError {
        RpcError {
            code,
            message: message.into(),
        }
    }

    /// INVALID_ARGUMENT: a bad setting, action or observation id.
    pub fn invalid(message: impl Into<String>) -> RpcError {
        RpcError::new(Code::InvalidArgument, message)
    }

    /// FAILED_PRECONDITION: a request that is valid but not now (step before join, ...).
    pub fn precondition(message: impl Into<String>) -> RpcError {
        RpcError::new(Code::FailedPrecondition, message)
    }

    /// The `google.rpc.Status` of this error.
    pub fn to_status(&self) -> tonic_types::Status {
        tonic_types::Status {
            code: self.code as i32,
            message: self.message.clone(),
            details: Vec::new(),
        }
    }
}

impl From<hexcpg_env::ConfigError> for RpcError {
    fn from(e: hexcpg_env::ConfigError) -> RpcError {
        RpcError::invalid(e.to_string())
    }
}

impl std::fmt::Display for RpcError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{:?}: {}", self.code, self.message)
    }
}
