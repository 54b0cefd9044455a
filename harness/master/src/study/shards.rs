//! How a study is run: [`Shard`] (`K/N` of a cluster array job) and [`Exec`] (threads, shard).

use super::errors::ShardRule;
use super::{StudyError, MAX_THREADS};

/// Shard `index` of `count` (0-based: `0 ≤ index < count`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shard {
    /// `K`: this shard runs the rows `i` with `i mod count = index`.
    pub index: usize,
    /// `N`: number of shards, in `[1, Shard::MAX]`.
    pub count: usize,
}

impl Shard {
    /// Most shards of a study.
    pub const MAX: usize = 100_000;

    /// A checked shard.
    pub fn new(index: usize, count: usize, spec: &str) -> Result<Shard, StudyError> {
        let e = |why: ShardRule| Err(StudyError::Shard { spec: spec.into(), why });
        if count == 0 || count > Shard::MAX {
            return e(ShardRule::CountOutOfRange { count, max: Shard::MAX });
        }
        if index >= count {
            return e(ShardRule::IndexOutOfRange { index, count });
        }
        Ok(Shard { index, count })
    }
    /// `"K/N"` (0-based `K`).
    pub fn parse(spec: &str) -> Result<Shard, StudyError> {
        let e = |why: ShardRule| StudyError::Shard { spec: spec.into(), why };
        let (k, n) = spec.split_once('/').ok_or_else(|| e(ShardRule::NotKOverN))?;
        let k: usize = k.trim().parse().map_err(|_| e(ShardRule::BadIndex))?;
        let n: usize = n.trim().parse().map_err(|_| e(ShardRule::BadCount))?;
        Shard::new(k, n, spec)
    }
    /// Row `i` belongs to this shard.
    pub fn has(&self, i: usize) -> bool {
        i % self.count == self.index
    }
}

/// How a study is run: threads and shard (neither changes any row).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Exec {
    /// Worker threads (`None`: one per core).
    pub threads: Option<usize>,
    /// Run only this shard's rows (`None`: all rows).
    pub shard: Option<Shard>,
}

impl Exec {
    /// Check the thread count.
    pub fn check(&self) -> Result<(), StudyError> {
        if let Some(n) = self.threads {
            if n == 0 || n > MAX_THREADS {
                return Err(StudyError::Threads { threads: n, max: MAX_THREADS });
            }
        }
        Ok(())
    }
}
