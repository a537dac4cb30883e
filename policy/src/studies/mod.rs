//! Studies: measurements of the library and the controllers that choose nothing by themselves
//! (docs/design.md sections 8 and 12): the library diagnosis (`hexcpg diagnose`).

pub mod diagnose;
