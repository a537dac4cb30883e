//! Studies: measurements of the library and the controllers (docs/design.md sections 8 and 12):
//! the tuned tripod's grid search (`tune`, `hexcpg tune-tripod`), the headroom study
//! (`headroom`, `hexcpg headroom`), the library diagnosis (`diagnose`, `hexcpg diagnose`), and
//! the fitted table of issue 35: its condition table (`conditions`, `hexcpg conditions`) and
//! its fit (`fit_table` with the proposals of `cmaes`, `hexcpg fit-table`).

pub mod cmaes;
pub mod conditions;
pub mod diagnose;
pub mod fit_table;
pub mod headroom;
pub mod tune;
