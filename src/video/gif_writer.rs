//! The GIF writer: frames streamed into an animated GIF with a fixed palette
//! ([`super::gif_palette`]), under a temporary name until every frame arrived.

use std::path::Path;
use std::sync::{Arc, mpsc};

use super::*;

/// Streams `expected` frames, each with its index in the clip, into a GIF: each shows until the
/// next (times from the clip's `fps`), the last one frame and `hold_s` longer. Written under a
/// temporary name, renamed into place only when every frame arrived.
pub(super) fn write_gif(
    path: &Path,
    frames: mpsc::Receiver<(usize, Arc<Frame>)>,
    expected: usize,
    (width, height): (u16, u16),
    fps: f64,
    hold_s: f64,
    run_colours: &[[u8; 3]],
) -> Result<()> {
    let temporary = temporary_path(path);
    let result = (|| -> Result<()> {
        // The file's own I/O errors (a full disk) are I/O failures naming the file; only an
        // image the format cannot hold is an image error.
        let gif_error = |e: ::gif::EncodingError| match e {
            ::gif::EncodingError::Io(cause) => Error::io(&temporary, cause),
            other => Error::Image(format!("writing the GIF: {other}")),
        };
        let file = std::fs::File::create(&temporary).map_err(|e| Error::io(&temporary, e))?;
        let mut palette = gif_palette::Palette::for_runs(run_colours);
        let mut encoder = ::gif::Encoder::new(BufWriter::new(file), width, height, palette.rgb())
            .map_err(gif_error)?;
        encoder
            .set_repeat(::gif::Repeat::Infinite)
            .map_err(gif_error)?;
        let centiseconds = |k: usize| (k as f64 * 100.0 / fps).round() as u16;
        // Each frame waits for the next, so that the last one can be given the hold.
        let mut pending: Option<(::gif::Frame<'static>, usize)> = None;
        // Before the first frame, no index: every pixel of it counts as changed.
        let mut previous_indices =
            vec![gif_palette::TRANSPARENT; usize::from(width) * usize::from(height)];
        let mut received = 0;
        for (k, frame) in frames {
            received += 1;
            // A frame shows until the next one the GIF takes.
            if let Some((mut previous, index)) = pending.take() {
                previous.delay = centiseconds(k) - centiseconds(index);
                encoder.write_frame(&previous).map_err(gif_error)?;
            }
            // Pixels that did not change are left transparent over the previous frame: long runs
            // of one index, which LZW packs small and fast.
            let buffer = palette.index_changes(&frame.rgba, &mut previous_indices);
            let gif_frame = ::gif::Frame {
                width,
                height,
                dispose: ::gif::DisposalMethod::Keep,
                transparent: Some(gif_palette::TRANSPARENT),
                buffer: std::borrow::Cow::Owned(buffer),
                ..Default::default()
            };
            pending = Some((gif_frame, k));
        }
        if received != expected {
            return Err(Error::Render(format!(
                "the clip stopped after {received} of {expected} frames; no GIF written"
            )));
        }
        if let Some((mut last, index)) = pending {
            let hold = (hold_s * 100.0).round() as u16;
            last.delay = (centiseconds(index + 1) - centiseconds(index)).saturating_add(hold);
            encoder.write_frame(&last).map_err(gif_error)?;
        }
        // The trailer and the buffer's last bytes, with their errors: a GIF that did not reach
        // the disk whole is not renamed into place.
        let buffered = encoder.into_inner().map_err(|e| Error::io(&temporary, e))?;
        buffered
            .into_inner()
            .map_err(|e| Error::io(&temporary, e.into_error()))?;
        Ok(())
    })();
    match result {
        Ok(()) => std::fs::rename(&temporary, path).map_err(|e| Error::io(path, e)),
        Err(e) => {
            let _ = std::fs::remove_file(&temporary);
            Err(e)
        }
    }
}
