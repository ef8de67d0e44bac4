//! `pathreel doctor`: the graphics adapters, and which one rendering would use.

use anyhow::Result;

use super::*;

pub(super) fn exec(choice: AdapterChoice) -> Result<()> {
    let adapters = pathreel::render::gpu::list_adapters();
    outln!("adapters found: {}", adapters.len());
    for adapter in &adapters {
        outln!("  {adapter}");
    }
    match pathreel::render::Gpu::new(choice) {
        Ok(gpu) => {
            outln!(
                "--adapter {choice:?} would use: {}",
                pathreel::render::gpu::describe(&gpu.info)
            );
            Ok(())
        }
        Err(e) => Err(e.into()),
    }
}
