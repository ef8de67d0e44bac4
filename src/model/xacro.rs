//! xacro in: a `.xacro` file, or a URDF that still holds xacro (`<xacro:…>` elements, `${…}`,
//! `$(arg …)`, `$(find …)` outside its comments), is expanded by the `xacro-rs` crate before it
//! is read, with `robot.xacro_args` as its arguments. `$(find NAME)` resolves as `package://` does
//! (`robot.package_path`, `ROS_PACKAGE_PATH`, `AMENT_PREFIX_PATH`, the file's folders);
//! `$(optenv …)` and `$(env …)` read the environment.

use std::path::Path;

use xacro_rs::XacroProcessor;
use xacro_rs::extensions::{ExtensionHandler, OptEnvExtension};

use super::LoadOptions;
use super::urdf::MeshResolver;

/// Whether `text` (from `path`) needs xacro: a `.xacro` file, or xacro outside the comments.
pub(super) fn needed(text: &str, path: &Path) -> bool {
    if path.extension().is_some_and(|e| e == "xacro") {
        return true;
    }
    let mut rest = text;
    loop {
        let comment = rest.find("<!--");
        let code = comment.map_or(rest, |c| &rest[..c]);
        if ["<xacro:", "${", "$(arg ", "$(find "]
            .iter()
            .any(|marker| code.contains(marker))
        {
            return true;
        }
        let Some(open) = comment else {
            return false;
        };
        let Some(close) = rest[open..].find("-->") else {
            return false;
        };
        rest = &rest[open + close + 3..];
    }
}

/// `$(find NAME)`: the package's folder, found as `package://` paths are.
struct Find(MeshResolver);

impl ExtensionHandler for Find {
    fn resolve(
        &self,
        command: &str,
        args_raw: &str,
    ) -> Result<Option<String>, Box<dyn std::error::Error>> {
        if command != "find" {
            return Ok(None);
        }
        let name = args_raw.trim();
        let root = self
            .0
            .package_root(name)
            .map_err(|why| format!("`$(find {name})`: {why}"))?;
        Ok(Some(root.display().to_string()))
    }

    fn as_any(&self) -> &dyn std::any::Any {
        self
    }
}

/// The URDF that `text` (the file at `path`, when `on_disk`) expands to.
pub(super) fn expand(
    text: &str,
    path: &Path,
    on_disk: bool,
    options: &LoadOptions,
) -> Result<String, String> {
    let mut builder = XacroProcessor::builder()
        .with_extension(Box::new(Find(MeshResolver::new(path, options))))
        .with_extension(Box::new(OptEnvExtension::new()));
    for (name, value) in &options.xacro_args {
        builder = builder.with_arg(name.clone(), value.clone());
    }
    let processor = builder.build();
    let expanded = if on_disk {
        processor.run(path)
    } else {
        processor.run_from_string(text)
    };
    expanded.map_err(|e| format!("xacro: {e}"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn xacro_is_told_apart_from_urdf() {
        let urdf = Path::new("r.urdf");
        assert!(needed("", Path::new("r.urdf.xacro")));
        assert!(needed(
            "<robot><xacro:property name=\"a\" value=\"1\"/></robot>",
            urdf
        ));
        assert!(needed("<link name=\"${prefix}base\"/>", urdf));
        assert!(!needed(
            "<!-- <xacro:include filename=\"$(find x)/a.xacro\"/> --><robot/>",
            urdf
        ));
        assert!(!needed(
            "<robot><origin xyz=\"$(optenv X 0 0 0)\"/></robot>",
            urdf
        ));
    }
}
