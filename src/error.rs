//! The library's one error type: every area's error, and the kind that
//! decides what a caller does with it — the command line's exit status,
//! the Python module's exception.
//!
//! Each area keeps its own `thiserror` type with the offending value
//! ([`Invalid`], [`ConfigError`], [`RecordError`], …); [`enum@Error`] gathers
//! them, and [`Error::kind`] classifies each variant once, by an
//! exhaustive match, so a new variant of an area's error cannot go
//! unclassified.

use thiserror::Error;

use crate::engine::RunError;
use crate::estimators::SetupError;
use crate::io::manifest::ShardError;
use crate::io::record::RecordError;
use crate::io::study_file::ConfigError;
use crate::io::{ExportError, WriteError};
use crate::model::earth::ModelError;
use crate::studies::StudyError;
use crate::studies::spec::Invalid;

/// What kind of failure an [`enum@Error`] is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ErrorKind {
    /// Input the library refuses — a value out of range, an unknown key,
    /// a file that is not what it should be. The message's first line
    /// names the key, flag, file or value (exit status 2).
    Invalid,
    /// The stop flag was raised before the run finished; nothing was
    /// written (exit status 130 or 143).
    Interrupted,
    /// Something that is not the input's fault: an output that cannot be
    /// written, a worker pool that cannot start (exit status 1).
    Failed,
}

/// Any error of the library.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum Error {
    /// A value outside what its key admits.
    #[error(transparent)]
    Invalid(#[from] Invalid),
    /// A study file that cannot be used.
    #[error(transparent)]
    Config(#[from] ConfigError),
    /// A user's record that cannot be read.
    #[error(transparent)]
    Record(#[from] RecordError),
    /// A shard that `merge` cannot use.
    #[error(transparent)]
    Shard(#[from] ShardError),
    /// A model object refused by its constructor.
    #[error(transparent)]
    Model(#[from] ModelError),
    /// An estimator that cannot be set up for the instrument.
    #[error(transparent)]
    Setup(#[from] SetupError),
    /// The run was stopped.
    #[error("interrupted")]
    Interrupted,
    /// Outputs could not be written.
    #[error(transparent)]
    Write(#[from] WriteError),
    /// An output could not be produced.
    #[error(transparent)]
    Export(#[from] ExportError),
    /// Another failure that is not the input's, with its reason.
    #[error("{0}")]
    Failed(String),
    /// An error with advice on the lines after its own.
    #[error("{error}\n{hint}")]
    Hinted {
        /// The error.
        error: Box<Error>,
        /// What to do about it.
        hint: String,
    },
}

impl Error {
    /// What kind of failure it is.
    ///
    /// ```
    /// use gyrolat::error::{Error, ErrorKind};
    /// use gyrolat::studies::spec::Invalid;
    ///
    /// let e = Error::from(Invalid::new("sensor.noise_deg_h", -1.0, "must be >= 0"));
    /// assert_eq!(e.kind(), ErrorKind::Invalid);
    /// assert_eq!(Error::Interrupted.kind(), ErrorKind::Interrupted);
    /// ```
    pub fn kind(&self) -> ErrorKind {
        match self {
            Error::Record(RecordError::Interrupted) => ErrorKind::Interrupted,
            Error::Invalid(_)
            | Error::Record(_)
            | Error::Shard(_)
            | Error::Model(_)
            | Error::Setup(_) => ErrorKind::Invalid,
            Error::Config(c) => match c {
                ConfigError::Read { .. } | ConfigError::Parse { .. } | ConfigError::Invalid(_) => {
                    ErrorKind::Invalid
                }
                ConfigError::Serialise(_) => ErrorKind::Failed,
            },
            Error::Interrupted => ErrorKind::Interrupted,
            Error::Write(_) | Error::Export(_) | Error::Failed(_) => ErrorKind::Failed,
            Error::Hinted { error, .. } => error.kind(),
        }
    }

    /// The error with `hint` on the lines after its first.
    pub fn with_hint(self, hint: impl Into<String>) -> Self {
        Error::Hinted {
            error: Box::new(self),
            hint: hint.into(),
        }
    }

    /// The refused value's [`Invalid`], if the error is one: what the
    /// command line renames from a study key to the flag that gave it.
    pub fn invalid_mut(&mut self) -> Option<&mut Invalid> {
        match self {
            Error::Invalid(i) | Error::Config(ConfigError::Invalid(i)) => Some(i),
            Error::Hinted { error, .. } => error.invalid_mut(),
            _ => None,
        }
    }
}

impl From<RunError> for Error {
    fn from(e: RunError) -> Self {
        match e {
            RunError::Interrupted => Error::Interrupted,
            e @ RunError::Kernel(_) => Error::Failed(e.to_string()),
            e @ RunError::PerReading { .. } => Error::Model(ModelError::Scan(e.to_string())),
        }
    }
}

impl From<StudyError> for Error {
    fn from(e: StudyError) -> Self {
        match e {
            StudyError::Invalid(i) => Error::Invalid(i),
            StudyError::Run(r) => r.into(),
        }
    }
}

impl From<::csv::Error> for Error {
    fn from(e: ::csv::Error) -> Self {
        Error::Export(e.into())
    }
}

impl From<serde_json::Error> for Error {
    fn from(e: serde_json::Error) -> Self {
        Error::Export(e.into())
    }
}
