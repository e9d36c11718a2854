//! Python bindings of dexspace: `Robot`, `DexterityMap`, `plan`, `follow`, `recover`, `tolerance`, `survey`, `view`.
//!
//! Units are SI (m, rad); poses are 4×4 float64 `world_from_tool` matrices. Bad input
//! raises `ValueError` with the CLI's one-line message, missing files
//! `FileNotFoundError`, and "no solution" / "no path" results are `None`.

mod arrays;
mod collision;
mod errors;
mod map;
mod plan;
mod progress;
mod recover;
mod robot;
mod survey;
mod tolerance;
mod view;

use pyo3::prelude::*;

#[pymodule]
fn _dexspace(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<robot::Robot>()?;
    m.add_class::<map::Map>()?;
    m.add_class::<plan::Plan>()?;
    m.add_class::<plan::Trajectory>()?;
    m.add_function(wrap_pyfunction!(plan::plan, m)?)?;
    m.add_function(wrap_pyfunction!(plan::follow, m)?)?;
    m.add_class::<view::Viewer>()?;
    m.add_function(wrap_pyfunction!(view::view, m)?)?;
    m.add_function(wrap_pyfunction!(recover::recover, m)?)?;
    m.add_class::<tolerance::Tolerance>()?;
    m.add_function(wrap_pyfunction!(tolerance::tolerance, m)?)?;
    m.add_function(wrap_pyfunction!(survey::survey, m)?)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add("BUILTIN_ROBOTS", dexspace::model::builtin::NAMES.to_vec())?;
    Ok(())
}
