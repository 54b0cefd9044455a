//! [`StudyError`]: what is wrong with a study, each variant naming the option, path or value.

use thiserror::Error;

/// A bad study specification (each names the option, path or value and the rule).
#[derive(Debug, Clone, PartialEq, Error)]
pub enum StudyError {
    /// A varied path that is not a settable parameter of the description, or given twice.
    #[error("parameter '{path}': {why}")]
    Path {
        /// The path as given, `instance.variable`.
        path: String,
        /// What is wrong.
        why: PathProblem,
    },
    /// The values of one grid path: empty, non-finite, or a `zip` length mismatch.
    #[error("grid '{path}': {why}")]
    Grid {
        /// The path whose values are wrong.
        path: String,
        /// What is wrong, e.g. `value NaN is not finite`.
        why: String,
    },
    /// A distribution with non-finite or out-of-range parameters, or of unknown kind.
    #[error("distribution of '{path}': {why}")]
    Dist {
        /// The path the distribution is for.
        path: String,
        /// The distribution as given and the rule it breaks.
        why: String,
    },
    /// A metric of an alias that is not recorded, of an unknown name, or without its option.
    #[error("metric '{alias}.{metric}': {why}")]
    Metric {
        /// The recorded alias the metric is asked of.
        alias: String,
        /// The metric name as given.
        metric: String,
        /// What is wrong (with the known names or the recorded aliases).
        why: String,
    },
    /// Any other bad specification (system, `t_end`, bounds, options, threads).
    #[error("{what}")]
    Bad {
        /// The option, the value and the rule, as a sentence.
        what: String,
    },
    /// A shard specification out of range or not of the form `K/N`.
    #[error("shard '{spec}': {why}")]
    Shard {
        /// The shard as given, e.g. `4/4`.
        spec: String,
        /// The rule it breaks.
        why: ShardRule,
    },
    /// Shard tables that cannot be merged (missing, of another study, duplicated, unreadable).
    #[error("merge: {what}")]
    Merge {
        /// The file and what is wrong with it.
        what: String,
    },
}

pub(super) fn bad<T>(what: impl Into<String>) -> Result<T, StudyError> {
    Err(StudyError::Bad { what: what.into() })
}

/// Why a varied path is refused ([`StudyError::Path`]).
#[derive(Debug, Clone, PartialEq, Error)]
pub enum PathProblem {
    /// The path is in the plan twice.
    #[error("given twice")]
    GivenTwice,
    /// The description refuses it: the master's error (unknown instance or variable, not
    /// settable, a value it refuses).
    #[error("{0}")]
    NotSettable(String),
}

/// The rule a shard specification breaks ([`StudyError::Shard`]).
#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum ShardRule {
    /// Not `K/N`.
    #[error("expected K/N, e.g. 0/4 (K is 0-based)")]
    NotKOverN,
    /// `K` is not a non-negative integer.
    #[error("K must be a non-negative integer (0-based)")]
    BadIndex,
    /// `N` is not a positive integer.
    #[error("N must be a positive integer")]
    BadCount,
    /// `N` outside `[1, max]`.
    #[error("the shard count must be in [1, {max}], got {count}")]
    CountOutOfRange {
        /// `N` as given.
        count: usize,
        /// The largest shard count.
        max: usize,
    },
    /// `K ≥ N`.
    #[error("the shard index must be in [0, {}] (0-based, below the count {count}), got {index}", count - 1)]
    IndexOutOfRange {
        /// `K` as given.
        index: usize,
        /// `N`.
        count: usize,
    },
}
