//! Studies: measurements of the library and the controllers (docs/design.md sections 8 and 12):
//! the tuned tripod's grid search (`tune`, `hexcpg tune-tripod`), the headroom study
//! (`headroom`, `hexcpg headroom`) and the library diagnosis (`diagnose`, `hexcpg diagnose`).

pub mod diagnose;
pub mod headroom;
pub mod tune;
