//! signal blocks (see the files of this module).

use crate::registry::Registry;

/// Register the kinds of this module.
pub fn register(_r: &mut Registry) {}
