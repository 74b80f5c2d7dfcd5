pub mod batch;
pub mod bindings;
mod buffers;
pub mod context;
pub mod harness;
mod kernels;
pub mod order;
pub mod shader;
pub mod vocabulary;

pub use batch::{GpuEngine, GpuRun, RunOptions};
pub use context::{list_adapters, AdapterSummary, GpuContext, GpuError};
