//! Small writers for results: VTK XML PolyData for ParaView, CSV tables, PNG plots.

pub mod csv;
pub mod plot;
pub mod vtk;
