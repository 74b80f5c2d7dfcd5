pub mod batch;
pub mod context;
pub mod order;
pub mod shader;

pub use batch::{GpuEngine, GpuRun, RunOptions};
pub use context::{list_adapters, GpuContext, GpuError};
