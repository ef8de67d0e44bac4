//! The MP4 writer: ffmpeg encoding H.264 from 4:2:0 frames converted here, under a temporary
//! name until it finishes.

use std::path::{Path, PathBuf};

use super::*;

/// ffmpeg encoding an MP4 from 4:2:0 frames on its stdin, under a temporary name until it
/// finishes. The frames are converted here (a SIMD converter, in the writer thread beside the
/// renderer) rather than by ffmpeg's scaler, which cost more CPU than x264 itself and read 2.7
/// times the bytes through the pipe. x264 at CRF 20 keeps the lines and flat colours crisp; the
/// `ultrafast` preset costs the least CPU beside the renderer on two cores (measured on the
/// default clip: 5.6 MB and +20 % over no MP4; `superfast` 3.6 MB and +30 %, `veryfast` 1.6 MB
/// and +40 %).
pub(super) struct Mp4Encoder {
    child: Option<std::process::Child>,
    stdin: Option<std::process::ChildStdin>,
    planes: Yuv420,
    temporary: PathBuf,
    target: PathBuf,
}

impl Mp4Encoder {
    /// ffmpeg reading `width` × `height` frames (sides rounded up to even) at `fps`, adding
    /// `hold_frames` copies of the last one.
    pub(super) fn start(
        ffmpeg: &Path,
        target: &Path,
        (width, height): (u32, u32),
        fps: f64,
        hold_frames: usize,
    ) -> Result<Self> {
        let temporary = temporary_path(target);
        let planes = Yuv420::new(width, height);
        let mut command = std::process::Command::new(ffmpeg);
        command
            .args(["-y", "-loglevel", "error"])
            .args(["-f", "rawvideo", "-pix_fmt", "yuv420p", "-s"])
            .arg(format!("{}x{}", planes.width, planes.height))
            .arg("-r")
            .arg(format!("{fps}"))
            .args([
                "-i",
                "-",
                "-c:v",
                "libx264",
                "-preset",
                "ultrafast",
                "-crf",
                "20",
            ]);
        if hold_frames > 0 {
            command
                .arg("-vf")
                .arg(format!("tpad=stop_mode=clone:stop={hold_frames}"));
        }
        // The stream says how its colours were converted, so players show the rendered ones.
        for (option, value) in [
            ("-color_range", "tv"),
            ("-colorspace", "bt709"),
            ("-color_primaries", "bt709"),
            ("-color_trc", "bt709"),
        ] {
            command.args([option, value]);
        }
        let mut child = command
            .args(["-f", "mp4"])
            .arg(&temporary)
            .stdin(std::process::Stdio::piped())
            .stdout(std::process::Stdio::null())
            .stderr(std::process::Stdio::piped())
            .spawn()
            .map_err(|e| Error::io(ffmpeg, e))?;
        // Before the first frame, so that x264's threads, started then, inherit it.
        lower_priority(child.id());
        let stdin = child.stdin.take();
        Ok(Mp4Encoder {
            child: Some(child),
            stdin,
            planes,
            temporary,
            target: target.to_path_buf(),
        })
    }

    pub(super) fn write(&mut self, frame: &Frame) -> Result<()> {
        use std::io::Write;
        let bytes = self.planes.convert(frame)?;
        let stdin = self
            .stdin
            .as_mut()
            .ok_or_else(|| Error::Render("ffmpeg's input is closed".into()))?;
        stdin
            .write_all(bytes)
            .map_err(|e| Error::Render(format!("ffmpeg stopped reading frames: {e}")))
    }

    /// Closes ffmpeg's input, waits for it, and renames the MP4 into place.
    pub(super) fn finish(mut self) -> Result<PathBuf> {
        drop(self.stdin.take());
        let child = self
            .child
            .take()
            .ok_or_else(|| Error::Render("ffmpeg has already finished".into()))?;
        let output = child
            .wait_with_output()
            .map_err(|e| Error::io(&self.temporary, e))?;
        if !output.status.success() {
            let _ = std::fs::remove_file(&self.temporary);
            return Err(Error::Render(format!(
                "ffmpeg failed: {}",
                String::from_utf8_lossy(&output.stderr).trim()
            )));
        }
        std::fs::rename(&self.temporary, &self.target).map_err(|e| Error::io(&self.target, e))?;
        Ok(self.target.clone())
    }

    /// Stops ffmpeg and removes its partial file.
    pub(super) fn abandon(mut self) {
        drop(self.stdin.take());
        if let Some(mut child) = self.child.take() {
            let _ = child.kill();
            let _ = child.wait();
        }
        let _ = std::fs::remove_file(&self.temporary);
    }
}

/// A frame as the MP4 encoder reads it, ffmpeg's `yuv420p`: BT.709 limited-range YCbCr, the
/// chroma halved both ways, the sides rounded up to even (x264's 4:2:0 wants them so) by
/// repeating the last column and row.
pub struct Yuv420 {
    width: u32,
    height: u32,
    /// The Y plane, then U, then V.
    bytes: Vec<u8>,
}

impl Yuv420 {
    /// Planes for frames of `width` × `height`.
    pub fn new(width: u32, height: u32) -> Self {
        let (width, height) = (width.next_multiple_of(2), height.next_multiple_of(2));
        let luma = width as usize * height as usize;
        Yuv420 {
            width,
            height,
            bytes: vec![0; luma + luma / 2],
        }
    }

    /// The planes' sides: the frame's, rounded up to even.
    pub fn size(&self) -> (u32, u32) {
        (self.width, self.height)
    }

    /// The planes of `frame` (of the size given to [`Yuv420::new`]), one after another.
    pub fn convert(&mut self, frame: &Frame) -> Result<&[u8]> {
        use yuvutils_rs::{BufferStoreMut, YuvPlanarImageMut};
        if (
            frame.width.next_multiple_of(2),
            frame.height.next_multiple_of(2),
        ) != self.size()
        {
            return Err(Error::Render(format!(
                "a {}x{} frame in a {}x{} clip",
                frame.width, frame.height, self.width, self.height
            )));
        }
        let (w, h) = (self.width as usize, self.height as usize);
        let (y, chroma) = self.bytes.split_at_mut(w * h);
        let (u, v) = chroma.split_at_mut(chroma.len() / 2);
        // The converter is given the frame's own rows: an odd last row shares its chroma row.
        let frame_rows = w * frame.height as usize;
        let mut planes = YuvPlanarImageMut {
            y_plane: BufferStoreMut::Borrowed(&mut y[..frame_rows]),
            y_stride: self.width,
            u_plane: BufferStoreMut::Borrowed(u),
            u_stride: self.width / 2,
            v_plane: BufferStoreMut::Borrowed(v),
            v_stride: self.width / 2,
            width: frame.width,
            height: frame.height,
        };
        yuvutils_rs::rgba_to_yuv420(
            &mut planes,
            &frame.rgba,
            frame.width * 4,
            yuvutils_rs::YuvRange::Limited,
            yuvutils_rs::YuvStandardMatrix::Bt709,
            yuvutils_rs::YuvConversionMode::Balanced,
        )
        .map_err(|e| Error::Render(format!("converting a frame for the MP4: {e}")))?;
        // The chroma already covers an odd side; the luma's extra column and row repeat.
        if frame.width as usize == w - 1 {
            for row in y.chunks_exact_mut(w) {
                row[w - 1] = row[w - 2];
            }
        }
        if frame.height as usize == h - 1 {
            let (above, last) = y.split_at_mut((h - 1) * w);
            last.copy_from_slice(&above[(h - 2) * w..]);
        }
        Ok(&self.bytes)
    }
}

pub(super) fn find_ffmpeg() -> Option<PathBuf> {
    let path = std::env::var_os("PATH")?;
    std::env::split_paths(&path)
        .map(|dir| dir.join("ffmpeg"))
        .find(|candidate| candidate.is_file())
}
