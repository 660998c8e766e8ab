//! A core usage as a Python dict: below both [`crate::errors`] (which attaches it to
//! `InfeasibleError`) and the modules that return it (`Plan.usage`).

use pyo3::prelude::*;
use pyo3::types::PyDict;

/// A usage as `{constraint: peak / limit}` for every set limit, in reporting order.
/// A peak that is not finite (unbounded: the flatness maps are singular) is `None`, as
/// the CLI's JSON has it (`null`), never `inf` or NaN.
pub fn usage_to_py<'py>(
    py: Python<'py>,
    usage: &dpcrane_core::Usage,
) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    for (k, v) in usage.iter() {
        d.set_item(k.name(), v.is_finite().then_some(v))?;
    }
    Ok(d)
}
