//! Typed errors of the simulated rig.
//!
//! Every error names the file, field or element it is about, so a user editing a
//! scene file or URDF can find the mistake without reading the source.

use std::path::PathBuf;

/// Any failure of the simulator: bad input files, unknown names, unreachable
/// push targets or output that could not be written.
#[derive(Debug, thiserror::Error)]
pub enum SimError {
    /// A file could not be read or written.
    #[error("{path}: {source}")]
    Io {
        /// The file concerned.
        path: PathBuf,
        /// The underlying I/O error.
        #[source]
        source: std::io::Error,
    },
    /// A TOML file (scene or catalogue) does not parse or does not match the schema.
    #[error("{path}: {message}")]
    Toml {
        /// The file concerned.
        path: PathBuf,
        /// The parser's message (it names the offending key and line).
        message: String,
    },
    /// A field of a scene or catalogue has an invalid value.
    #[error("{path}: field `{field}`: {message}")]
    InvalidField {
        /// The file concerned.
        path: PathBuf,
        /// Dotted path of the field, e.g. `pushes.centre.speed`.
        field: String,
        /// What is wrong with it.
        message: String,
    },
    /// A name (object, pose, push, camera, link) is not defined; the valid names are listed.
    #[error("unknown {kind} `{name}`; valid names: {}", valid.join(", "))]
    UnknownName {
        /// What kind of thing was looked up (`object`, `pose`, `push`, ...).
        kind: &'static str,
        /// The name that was asked for.
        name: String,
        /// The names that exist.
        valid: Vec<String>,
    },
    /// A URDF file does not parse or is inconsistent (e.g. a joint refers to a missing link).
    #[error("{path}: URDF element {element}: {message}")]
    Urdf {
        /// The URDF file.
        path: PathBuf,
        /// The offending element, e.g. `<joint name="lift_1">` or `<robot>`.
        element: String,
        /// What is wrong with it.
        message: String,
    },
    /// Inverse kinematics found no joint configuration reaching the target
    /// within tolerance and joint limits.
    #[error(
        "inverse kinematics cannot reach {what} at ({:.4}, {:.4}, {:.4}) m: residual {:.2} mm / {:.2} deg",
        target[0], target[1], target[2], position_error * 1e3, angle_error.to_degrees()
    )]
    Unreachable {
        /// Which target (e.g. `push \`centre\` start`).
        what: String,
        /// Target tool position in world coordinates (m).
        target: [f32; 3],
        /// Remaining position error (m).
        position_error: f32,
        /// Remaining tool-axis angle error (rad).
        angle_error: f32,
    },
    /// An image could not be encoded or written.
    #[error("{path}: image: {message}")]
    Image {
        /// The file concerned.
        path: PathBuf,
        /// The encoder's message.
        message: String,
    },
}

impl SimError {
    pub(crate) fn io(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        SimError::Io {
            path: path.into(),
            source,
        }
    }

    pub(crate) fn field(path: impl Into<PathBuf>, field: impl Into<String>, message: impl Into<String>) -> Self {
        SimError::InvalidField {
            path: path.into(),
            field: field.into(),
            message: message.into(),
        }
    }

    pub(crate) fn unknown<'a>(kind: &'static str, name: &str, valid: impl IntoIterator<Item = &'a String>) -> Self {
        SimError::UnknownName {
            kind,
            name: name.to_string(),
            valid: valid.into_iter().cloned().collect(),
        }
    }
}

/// Result type of this crate.
pub type Result<T> = std::result::Result<T, SimError>;

/// Deserialises TOML text, naming `path` in the error.
pub(crate) fn from_toml<T: serde::de::DeserializeOwned>(text: &str, path: &std::path::Path) -> Result<T> {
    toml::from_str(text).map_err(|e| SimError::Toml {
        path: path.to_path_buf(),
        message: e.to_string(),
    })
}

/// Reads a whole file, naming it in the error.
pub(crate) fn read_file(path: &std::path::Path) -> Result<String> {
    std::fs::read_to_string(path).map_err(|e| SimError::io(path, e))
}
