//! Errors of the physics layer: every invalid value names its field and the allowed range.

use std::path::PathBuf;

/// A field of a model that holds a value outside its allowed range.
///
/// `field` is the dotted path of the field as it appears in the TOML schema
/// (for example `mie.phase_g`), so the message can be acted on directly.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("invalid {field} = {value}: allowed {allowed}")]
pub struct InvalidField {
    /// Dotted path of the field, as named in the TOML schema.
    pub field: String,
    /// The rejected value, as text.
    pub value: String,
    /// The allowed range or set, in words.
    pub allowed: String,
}

impl InvalidField {
    /// Builds the error for `field`, holding `value`, which should lie in `allowed`.
    pub fn new(field: impl Into<String>, value: impl std::fmt::Display, allowed: impl Into<String>) -> Self {
        Self { field: field.into(), value: value.to_string(), allowed: allowed.into() }
    }
}

/// Any error of `atmo-core`: bad values, unreadable or malformed files.
#[derive(Debug, thiserror::Error)]
pub enum AtmoError {
    /// A value outside its allowed range.
    #[error(transparent)]
    Invalid(#[from] InvalidField),
    /// A file that could not be read.
    #[error("cannot read {path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The operating system's reason.
        source: std::io::Error,
    },
    /// A TOML document that does not follow the schema.
    #[error("{origin}: {message}")]
    Parse {
        /// Where the text came from (a file path, or `<string>`).
        origin: String,
        /// The parser's message, with line and column.
        message: String,
    },
    /// A value outside its range inside a file: names the file as well as the field.
    #[error("{origin}: {source}")]
    InvalidIn {
        /// Where the text came from.
        origin: String,
        /// The field error.
        source: InvalidField,
    },
    /// A failure of the sun-position algorithm (dates outside -2000..6000, ...).
    #[error("sun position: {0}")]
    Sun(String),
}

impl AtmoError {
    /// A TOML parse error as one line: `origin: line L, column C: message`.
    pub fn toml(origin: &str, text: &str, error: &toml::de::Error) -> Self {
        let position = error.span().map(|span| {
            let before = &text[..span.start.min(text.len())];
            let line = before.matches('\n').count() + 1;
            let column = before.len() - before.rfind('\n').map_or(0, |i| i + 1) + 1;
            format!("line {line}, column {column}: ")
        });
        let message = error.message().split_whitespace().collect::<Vec<_>>().join(" ");
        AtmoError::Parse { origin: origin.into(), message: format!("{}{message}", position.unwrap_or_default()) }
    }
}

/// Parses a TOML document into `T` and validates it; errors name `origin` (a file path or
/// `<string>`), and for a bad value the field and its range.
pub(crate) fn parse_toml<T: serde::de::DeserializeOwned>(
    text: &str,
    origin: &str,
    validate: impl FnOnce(&T) -> Result<(), InvalidField>,
) -> Result<T, AtmoError> {
    let value: T = toml::from_str(text).map_err(|e| AtmoError::toml(origin, text, &e))?;
    validate(&value).map_err(|source| AtmoError::InvalidIn { origin: origin.into(), source })?;
    Ok(value)
}

/// Reads a text file, naming it in the error.
pub(crate) fn read_text(path: &std::path::Path) -> Result<String, AtmoError> {
    std::fs::read_to_string(path).map_err(|source| AtmoError::Io { path: path.into(), source })
}

/// Checks that `value` is finite and within `[min, max]`.
pub fn check_range(field: &str, value: f64, min: f64, max: f64) -> Result<(), InvalidField> {
    if value.is_finite() && value >= min && value <= max {
        Ok(())
    } else {
        Err(InvalidField::new(field, value, format!("a finite number in [{min}, {max}]")))
    }
}

/// Checks that `value` is finite and within `(min, max]` (the lower bound excluded).
pub fn check_above(field: &str, value: f64, min: f64, max: f64) -> Result<(), InvalidField> {
    if value.is_finite() && value > min && value <= max {
        Ok(())
    } else {
        Err(InvalidField::new(field, value, format!("a finite number in ({min}, {max}]")))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn invalid_field_message_names_field_value_and_range() {
        let e = InvalidField::new("mie.phase_g", 1.5, "(-1, 1)");
        assert_eq!(e.to_string(), "invalid mie.phase_g = 1.5: allowed (-1, 1)");
    }

    #[test]
    fn toml_errors_are_one_line_with_position() {
        let text = "a = 1\nb = [1,\n";
        let err = toml::from_str::<toml::Table>(text).unwrap_err();
        let e = AtmoError::toml("sky.toml", text, &err).to_string();
        assert!(e.starts_with("sky.toml: line "), "{e}");
        assert_eq!(e.lines().count(), 1);
    }

    #[test]
    fn range_checks_reject_nan_and_bounds() {
        assert!(check_range("x", 0.0, 0.0, 1.0).is_ok());
        assert!(check_range("x", f64::NAN, 0.0, 1.0).is_err());
        assert!(check_range("x", 1.1, 0.0, 1.0).is_err());
        assert!(check_above("x", 0.0, 0.0, 1.0).is_err());
        assert!(check_above("x", 1.0, 0.0, 1.0).is_ok());
        assert!(check_above("x", f64::INFINITY, 0.0, f64::INFINITY).is_err());
    }
}
