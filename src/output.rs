//! Writing output files so that a reader never sees half a file.

use std::path::{Path, PathBuf};

use crate::error::{Error, Result};

/// Writes `bytes` to a temporary file beside `path`, then renames it into place: an interrupted
/// write leaves the old file (or none), never a truncated one.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    let temporary = temporary_path(path);
    std::fs::write(&temporary, bytes).map_err(|e| {
        // A write that fails half way (a full disk) leaves no partial file behind.
        let _ = std::fs::remove_file(&temporary);
        Error::io(&temporary, e)
    })?;
    std::fs::rename(&temporary, path).map_err(|e| {
        let _ = std::fs::remove_file(&temporary);
        Error::io(path, e)
    })
}

/// The name a file is written under before it is complete: `.name.partial` in the same folder.
pub fn temporary_path(path: &Path) -> PathBuf {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    path.with_file_name(format!(".{name}.partial"))
}

/// Encodes 8-bit pixels (`colour` says RGB or RGBA) as PNG bytes, favouring speed over size.
pub fn encode_png(
    width: u32,
    height: u32,
    pixels: &[u8],
    colour: image::ExtendedColorType,
) -> Result<Vec<u8>> {
    let mut bytes = Vec::new();
    image::ImageEncoder::write_image(
        image::codecs::png::PngEncoder::new_with_quality(
            &mut bytes,
            image::codecs::png::CompressionType::Fast,
            image::codecs::png::FilterType::Paeth,
        ),
        pixels,
        width,
        height,
        colour,
    )
    .map_err(|e| Error::Image(format!("encoding a PNG: {e}")))?;
    Ok(bytes)
}

/// Creates `dir` (and parents) and checks a file can be written there, before long work starts.
pub fn ensure_writable_dir(dir: &Path) -> Result<()> {
    std::fs::create_dir_all(dir).map_err(|e| folder_error(dir, "cannot create the folder", e))?;
    probe(dir)
}

/// Checks, creating nothing, that `dir` could be made and written to: the nearest folder of it
/// that exists must be a writable folder. Output folders are made only when the work starts.
pub fn check_writable_target(dir: &Path) -> Result<()> {
    let existing = nearest_existing(dir);
    if !existing.is_dir() {
        return Err(folder_error(
            dir,
            &format!(
                "{} is not a folder, so nothing can be written below it",
                existing.display()
            ),
            std::io::Error::from(std::io::ErrorKind::NotADirectory),
        ));
    }
    let probe_file = existing.join(".pathreel-write-check");
    std::fs::write(&probe_file, b"").map_err(|e| {
        let what = if existing == dir {
            "cannot write files in it".to_string()
        } else {
            format!("cannot be made: {} takes no files", existing.display())
        };
        folder_error(dir, &what, e)
    })?;
    let _ = std::fs::remove_file(&probe_file);
    Ok(())
}

/// Free bytes on the disk that `dir` (or its nearest existing folder) is on, where the system
/// says.
pub fn free_space(dir: &Path) -> Option<u64> {
    fs2::available_space(nearest_existing(dir)).ok()
}

fn nearest_existing(dir: &Path) -> PathBuf {
    let mut candidate = if dir.as_os_str().is_empty() {
        PathBuf::from(".")
    } else {
        dir.to_path_buf()
    };
    while !candidate.exists() {
        match candidate.parent() {
            Some(parent) if !parent.as_os_str().is_empty() => candidate = parent.to_path_buf(),
            _ => return PathBuf::from("."),
        }
    }
    candidate
}

fn probe(dir: &Path) -> Result<()> {
    let probe = dir.join(".pathreel-write-check");
    std::fs::write(&probe, b"").map_err(|e| folder_error(dir, "cannot write files in it", e))?;
    let _ = std::fs::remove_file(&probe);
    Ok(())
}

fn folder_error(dir: &Path, what: &str, e: std::io::Error) -> Error {
    Error::io(dir, std::io::Error::new(e.kind(), format!("{what} ({e})")))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn writes_and_replaces_without_leftovers() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("a.txt");
        write_atomic(&path, b"one").unwrap();
        write_atomic(&path, b"two").unwrap();
        assert_eq!(std::fs::read(&path).unwrap(), b"two");
        let names: Vec<_> = std::fs::read_dir(dir.path()).unwrap().collect();
        assert_eq!(names.len(), 1);
    }

    #[test]
    fn a_target_folder_is_checked_without_being_made() {
        let dir = tempfile::tempdir().unwrap();
        let target = dir.path().join("a/b/frames");
        check_writable_target(&target).unwrap();
        assert!(!dir.path().join("a").exists(), "nothing is created");
        let file = dir.path().join("f");
        std::fs::write(&file, b"x").unwrap();
        let e = check_writable_target(&file.join("frames"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("not a folder"), "{e}");
        assert!(free_space(&target).is_some_and(|b| b > 0));
    }

    #[test]
    fn unwritable_folder_is_reported() {
        let e = write_atomic(Path::new("/proc/no/such/dir/x"), b"x").unwrap_err();
        assert!(e.to_string().contains("/proc/no/such/dir"), "{e}");
    }
}
