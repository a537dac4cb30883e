//! How a subcommand prints its result (one JSON object with `--json`, else text) and words a
//! config check's error as a flag's.

use std::fmt::Display;

use serde::Serialize;

/// Prints `value` as one line of JSON when `json`, else the text `text` makes (whole lines,
/// each ending in a newline).
pub fn emit<T: Serialize + ?Sized>(
    json: bool,
    value: &T,
    text: impl FnOnce() -> String,
) -> Result<(), String> {
    if json {
        println!(
            "{}",
            serde_json::to_string(value).map_err(|e| e.to_string())?
        );
    } else {
        print!("{}", text());
    }
    Ok(())
}

/// `value` as a JSON value, to add keys to.
pub fn to_value<T: Serialize + ?Sized>(value: &T) -> Result<serde_json::Value, String> {
    serde_json::to_value(value).map_err(|e| e.to_string())
}

/// A config check's error as a flag's: `heights = 0.5 ...` becomes `--heights = 0.5 ...`.
pub fn flag_error(e: impl Display) -> String {
    format!("--{}", e.to_string().replacen('_', "-", 1))
}

/// `n` with `noun` in the singular for 1 and the plural (`noun` + `s`) otherwise: `1 thread`,
/// `2 threads`, `0 videos`.
pub fn count(n: u64, noun: &str) -> String {
    if n == 1 {
        format!("1 {noun}")
    } else {
        format!("{n} {noun}s")
    }
}

#[cfg(test)]
mod count_tests {
    #[test]
    fn one_is_singular_the_rest_plural() {
        assert_eq!(super::count(1, "thread"), "1 thread");
        assert_eq!(super::count(0, "video"), "0 videos");
        assert_eq!(super::count(3, "path"), "3 paths");
    }
}
