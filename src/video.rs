//! The comparison clip: numbered PNG frames, an animated GIF, and an MP4 when ffmpeg is around.

use std::io::BufWriter;
use std::path::{Path, PathBuf};
use std::sync::{Arc, mpsc};
use std::time::Instant;

use crate::error::{Error, Result};
use crate::output::{ensure_writable_dir, temporary_path, write_atomic};
use crate::render::{Comparison, ComparisonRenderer, Frame, PendingFrame, RenderOptions};

/// Whether to make an MP4.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Mp4 {
    /// When ffmpeg is on the PATH.
    #[default]
    Auto,
    /// Always; fail without ffmpeg.
    On,
    /// Never.
    Off,
}

/// Clip options. Every field's default is in its doc comment.
#[derive(Debug, Clone)]
pub struct ClipOptions {
    /// Frames per second of the clip. Default 30.
    pub fps: f64,
    /// Sim seconds per clip second. Default 5.
    pub speed: f64,
    /// How long the last frame is held (s). Default 2.
    pub hold_s: f64,
    /// Output folder: `frames/`, `comparison.gif`, `comparison.mp4`. Default `out`.
    pub out_dir: PathBuf,
    /// Default auto.
    pub mp4: Mp4,
    /// Write the GIF. Default true.
    pub gif: bool,
    /// The GIF's highest frame rate: it takes every round(fps / gif_fps)-th frame of the clip
    /// (every frame where the clip's own rate is not above it), and the last, each shown until
    /// the next. Default 15: at the default 30 fps half the frames, half the GIF's size and
    /// encoding time; the MP4 and the PNG frames keep them all.
    pub gif_fps: f64,
    /// Write the numbered PNG frames. Default true.
    pub png_frames: bool,
    /// The most frames the clip may have. Default [`DEFAULT_MAX_FRAMES`].
    pub max_frames: usize,
    /// Refuse a clip whose estimated size is beyond the output disk's free space. Default true.
    pub check_free_space: bool,
}

impl Default for ClipOptions {
    fn default() -> Self {
        ClipOptions {
            fps: 30.0,
            speed: 5.0,
            hold_s: 2.0,
            out_dir: PathBuf::from("out"),
            mp4: Mp4::Auto,
            gif: true,
            gif_fps: 15.0,
            png_frames: true,
            max_frames: DEFAULT_MAX_FRAMES,
            check_free_space: true,
        }
    }
}

/// The most frames a clip may have unless `--max-frames` says otherwise.
pub const DEFAULT_MAX_FRAMES: usize = 100_000;

impl ClipOptions {
    /// Checks the numbers before any work starts.
    pub fn validate(&self) -> Result<()> {
        for (name, value, high) in [
            ("--fps", self.fps, 240.0),
            ("--speed", self.speed, 1000.0),
            ("--gif-fps", self.gif_fps, 240.0),
        ] {
            if !(value.is_finite() && value > 0.0 && value <= high) {
                return Err(Error::Usage(format!(
                    "{name} {value}: must be a number in (0, {high}]"
                )));
            }
        }
        if !(self.hold_s.is_finite() && (0.0..=3600.0).contains(&self.hold_s)) {
            return Err(Error::Usage(format!(
                "--hold {}: must be 0 to 3600 seconds",
                self.hold_s
            )));
        }
        if self.max_frames == 0 {
            return Err(Error::Usage("--max-frames 0: must be at least 1".into()));
        }
        Ok(())
    }

    /// Refuses a clip of `duration_s` sim seconds at `width` × `height` that would have more
    /// frames than `max_frames`, or that would not fit in the free space of the output disk,
    /// before the first frame is drawn.
    pub fn check_size(&self, duration_s: f64, width: u32, height: u32) -> Result<()> {
        let (playing, holding) = self.frame_counts(duration_s);
        let frames = playing + holding;
        if frames > self.max_frames {
            return Err(Error::Usage(format!(
                "the clip would have {frames} frames ({playing} playing, {holding} holding the \
                 last): more than --max-frames {}; lower --fps or --hold, raise --speed, or \
                 raise --max-frames",
                self.max_frames
            )));
        }
        let estimate = estimated_bytes(frames, width, height, self.gif)
            * u64::from(self.png_frames || self.gif)
            / if self.png_frames { 1 } else { 3 };
        if let Some(free) = crate::output::free_space(&self.out_dir)
            && self.check_free_space
            && estimate > free
        {
            return Err(Error::Usage(format!(
                "the clip would write about {} MB to {} but its disk has {} MB free (free \
                 space, lower --width/--height/--fps, or --ignore-free-space to try anyway)",
                estimate / 1_000_000,
                self.out_dir.display(),
                free / 1_000_000
            )));
        }
        Ok(())
    }

    /// The GIF takes frame k of the `playing` frames when k is a multiple of this, and the last.
    pub fn gif_step(&self) -> usize {
        (self.fps / self.gif_fps).round().max(1.0) as usize
    }

    /// Whether frame `k` of `playing` goes into the GIF.
    pub fn in_gif(&self, k: usize, playing: usize) -> bool {
        k.is_multiple_of(self.gif_step()) || k + 1 == playing
    }

    /// Frames that play the runs (frame k shows sim time k × speed / fps) and frames that hold.
    pub fn frame_counts(&self, duration_s: f64) -> (usize, usize) {
        let playing = (duration_s * self.fps / self.speed + 1e-9)
            .floor()
            .min(1e12) as usize
            + 1;
        let holding = (self.hold_s * self.fps).round().min(1e12) as usize;
        (playing, holding)
    }
}

/// About how many bytes a clip of `frames` frames writes: PNG frames (at most 0.6 bytes a pixel
/// for these scenes; measured 0.2–0.3) and the GIF (at most 0.25 bytes a pixel a frame).
pub fn estimated_bytes(frames: usize, width: u32, height: u32, gif: bool) -> u64 {
    let pixels = u64::from(width) * u64::from(height);
    let per_frame = pixels * 6 / 10 + if gif { pixels / 4 } else { 0 };
    per_frame.saturating_mul(frames as u64)
}

/// What a clip render produced.
#[derive(Debug, Clone)]
pub struct ClipSummary {
    /// Frames rendered.
    pub frames: usize,
    /// Wall time (s).
    pub seconds: f64,
    /// Where the numbered frames are, unless they were not asked for.
    pub frames_dir: Option<PathBuf>,
    /// The GIF, unless it was not asked for.
    pub gif: Option<PathBuf>,
    /// The MP4, when ffmpeg made one.
    pub mp4: Option<PathBuf>,
    /// The adapter that drew it.
    pub adapter: String,
    /// Samples per pixel (4 with MSAA).
    pub samples: u32,
}

/// The name of frame `k` in the frames folder.
pub fn frame_name(k: usize) -> String {
    format!("frame_{k:05}.png")
}

/// Encodes an RGBA frame as PNG bytes.
pub fn encode_png(frame: &Frame) -> Result<Vec<u8>> {
    crate::output::encode_png(
        frame.width,
        frame.height,
        &frame.rgba,
        image::ExtendedColorType::Rgba8,
    )
}

/// Renders the whole clip. `progress(done, total)` is called after every frame.
pub fn render_clip(
    comparison: &Comparison,
    render: RenderOptions,
    clip: &ClipOptions,
    mut progress: impl FnMut(usize, usize),
) -> Result<ClipSummary> {
    clip.validate()?;
    let started = Instant::now();
    let frames_dir = clip.out_dir.join("frames");
    let ffmpeg = match clip.mp4 {
        Mp4::Off => None,
        Mp4::Auto => find_ffmpeg(),
        Mp4::On => Some(find_ffmpeg().ok_or_else(|| {
            Error::Usage(
                "--mp4 on: ffmpeg is not on the PATH (install it, or use --mp4 off)".into(),
            )
        })?),
    };
    let duration = comparison.duration_s();
    clip.check_size(duration, render.width, render.height)?;
    crate::output::check_writable_target(&frames_dir)?;
    // GIF sides are 16-bit; the adapter's texture limit is far below that.
    let gif_size = (
        render.width.min(u32::from(u16::MAX)) as u16,
        render.height.min(u32::from(u16::MAX)) as u16,
    );
    let (width, height) = (render.width, render.height);
    let mut renderer = ComparisonRenderer::new(comparison, render)?;
    let (playing, holding) = clip.frame_counts(duration);
    let total = playing + holding;
    // Every check passed: only now is the output folder made.
    if clip.png_frames {
        ensure_writable_dir(&frames_dir)?;
        clear_old_frames(&frames_dir)?;
    } else {
        ensure_writable_dir(&clip.out_dir)?;
    }
    let mp4_path = clip.out_dir.join("comparison.mp4");
    // The MP4 is encoded while the frames are drawn: ffmpeg reads raw frames on its stdin.
    let mut encoder = match &ffmpeg {
        Some(ffmpeg) => Some(Mp4Encoder::start(
            ffmpeg,
            &mp4_path,
            (width, height),
            clip.fps,
            holding,
        )?),
        None => None,
    };

    let gif_path = clip.out_dir.join("comparison.gif");
    // Each finished frame is shared by the writers, not copied for each.
    let (png_sender, png_receiver) = mpsc::sync_channel::<(usize, Arc<Frame>)>(WRITER_QUEUE);
    let (gif_sender, gif_receiver) = mpsc::sync_channel::<(usize, Arc<Frame>)>(WRITER_QUEUE);
    let (mp4_sender, mp4_receiver) = mpsc::sync_channel::<Arc<Frame>>(WRITER_QUEUE);
    let result = std::thread::scope(|scope| -> Result<()> {
        let png_dir = frames_dir.clone();
        let png_enabled = clip.png_frames;
        let png_worker = scope.spawn(move || -> Result<()> {
            yield_to_the_renderer();
            for (k, frame) in png_receiver {
                if png_enabled {
                    write_atomic(&png_dir.join(frame_name(k)), &encode_png(&frame)?)?;
                }
            }
            Ok(())
        });
        let mp4_worker = encoder.as_mut().map(|encoder| {
            scope.spawn(move || -> Result<()> {
                yield_to_the_renderer();
                // ffmpeg itself repeats the last frame for the hold.
                for frame in mp4_receiver {
                    encoder.write(&frame)?;
                }
                Ok(())
            })
        });
        // FXAA and labels run here, beside the adapter drawing the next frame.
        let (finish_sender, finish_receiver) = mpsc::sync_channel::<(usize, PendingFrame)>(2);
        let (gif_enabled, mp4_enabled) = (clip.gif, mp4_worker.is_some());
        let finisher = scope.spawn(move || -> Result<()> {
            for (k, pending) in finish_receiver {
                let frame = Arc::new(pending.finish());
                if gif_enabled
                    && clip.in_gif(k, playing)
                    && gif_sender.send((k, Arc::clone(&frame))).is_err()
                {
                    break;
                }
                if mp4_enabled && mp4_sender.send(Arc::clone(&frame)).is_err() {
                    break;
                }
                if png_sender.send((k, frame)).is_err() {
                    break;
                }
            }
            Ok(())
        });
        let run_colours: Vec<[u8; 3]> = comparison.runs.iter().map(|r| r.record.colour).collect();
        let gif_worker = clip.gif.then(|| {
            let path = gif_path.clone();
            let (fps, hold_s) = (clip.fps, clip.hold_s);
            let expected = (0..playing).filter(|&k| clip.in_gif(k, playing)).count();
            scope.spawn(move || -> Result<()> {
                yield_to_the_renderer();
                write_gif(
                    &path,
                    gif_receiver,
                    expected,
                    gif_size,
                    fps,
                    hold_s,
                    &run_colours,
                )
            })
        });
        let mut send_result = Ok(());
        for k in 0..playing {
            let t = (k as f64 * clip.speed / clip.fps).min(duration);
            let pending = match renderer.render_pending(t) {
                Ok(pending) => pending,
                Err(e) => {
                    send_result = Err(e);
                    break;
                }
            };
            if finish_sender.send((k, pending)).is_err() {
                break;
            }
            progress(k + 1, total);
        }
        drop(finish_sender);
        // A worker that panicked is a bug: report it with its message, before any error it
        // caused downstream (a writer whose input stopped early).
        let finish_result = joined(finisher, "the frame finisher");
        let png_result = joined(png_worker, "the PNG writer");
        let gif_result = gif_worker.map_or(Ok(()), |w| joined(w, "the GIF writer"));
        let mp4_result = mp4_worker.map_or(Ok(()), |w| joined(w, "the MP4 writer"));
        finish_result
            .and(send_result)
            .and(png_result)
            .and(gif_result)
            .and(mp4_result)
    });
    let mp4 = match (result, encoder) {
        (Ok(()), Some(encoder)) => Some(encoder.finish()?),
        (Ok(()), None) => None,
        (Err(e), encoder) => {
            if let Some(encoder) = encoder {
                encoder.abandon();
            }
            return Err(e);
        }
    };

    // The hold: copies of the last frame, so the numbered frames alone replay the clip.
    if clip.png_frames {
        let last = frames_dir.join(frame_name(playing - 1));
        for k in playing..total {
            let target = frames_dir.join(frame_name(k));
            let temporary = temporary_path(&target);
            std::fs::copy(&last, &temporary).map_err(|e| {
                let _ = std::fs::remove_file(&temporary);
                Error::io(&temporary, e)
            })?;
            std::fs::rename(&temporary, &target).map_err(|e| Error::io(&target, e))?;
            progress(k + 1, total);
        }
    }
    Ok(ClipSummary {
        frames: total,
        seconds: started.elapsed().as_secs_f64(),
        frames_dir: clip.png_frames.then_some(frames_dir),
        gif: clip.gif.then_some(gif_path),
        mp4,
        adapter: crate::render::gpu::describe(renderer.adapter_info()),
        samples: renderer.sample_count(),
    })
}

/// ffmpeg encoding an MP4 from 4:2:0 frames on its stdin, under a temporary name until it
/// finishes. The frames are converted here (a SIMD converter, in the writer thread beside the
/// renderer) rather than by ffmpeg's scaler, which cost more CPU than x264 itself and read 2.7
/// times the bytes through the pipe. x264 at CRF 20 keeps the lines and flat colours crisp; the
/// `ultrafast` preset costs the least CPU beside the renderer on two cores (measured on the
/// default clip: 5.6 MB and +20 % over no MP4; `superfast` 3.6 MB and +30 %, `veryfast` 1.6 MB
/// and +40 %).
struct Mp4Encoder {
    child: Option<std::process::Child>,
    stdin: Option<std::process::ChildStdin>,
    planes: Yuv420,
    temporary: PathBuf,
    target: PathBuf,
}

impl Mp4Encoder {
    /// ffmpeg reading `width` × `height` frames (sides rounded up to even) at `fps`, adding
    /// `hold_frames` copies of the last one.
    fn start(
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

    fn write(&mut self, frame: &Frame) -> Result<()> {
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
    fn finish(mut self) -> Result<PathBuf> {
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
    fn abandon(mut self) {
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

/// Frames a writer may fall behind the finisher.
const WRITER_QUEUE: usize = 6;

/// Lowers the calling thread's priority, so that the writers take the cores when the adapter
/// leaves one free rather than slowing it down (they have frames queued to fill the gaps).
fn yield_to_the_renderer() {
    lower_priority(0);
}

/// Sets a thread's nice value to 10 (Linux; elsewhere nothing). On Linux, nice is a thread's
/// own and its new threads inherit it; `thread` 0 is the calling thread, and a child process's
/// id names its first thread.
fn lower_priority(thread: u32) {
    #[cfg(target_os = "linux")]
    // SAFETY: setpriority only reads its arguments. Failing (no such thread) changes nothing.
    unsafe {
        libc::setpriority(libc::PRIO_PROCESS, thread, 10);
    }
    #[cfg(not(target_os = "linux"))]
    let _ = thread;
}

/// The result of a worker thread; a panic becomes an error naming the `task` and its message.
fn joined<T>(handle: std::thread::ScopedJoinHandle<'_, Result<T>>, task: &str) -> Result<T> {
    handle
        .join()
        .unwrap_or_else(|payload| Err(Error::from_panic(task, payload.as_ref())))
}

/// Removes the numbered frames of an earlier render (and half-written files), so the folder holds
/// exactly this clip's frames.
fn clear_old_frames(dir: &Path) -> Result<()> {
    let entries = std::fs::read_dir(dir).map_err(|e| Error::io(dir, e))?;
    for entry in entries.flatten() {
        let name = entry.file_name().to_string_lossy().into_owned();
        let ours = (name.starts_with("frame_") && name.ends_with(".png"))
            || (name.starts_with(".frame_") && name.ends_with(".partial"));
        if ours {
            std::fs::remove_file(entry.path()).map_err(|e| Error::io(entry.path(), e))?;
        }
    }
    Ok(())
}

fn find_ffmpeg() -> Option<PathBuf> {
    let path = std::env::var_os("PATH")?;
    std::env::split_paths(&path)
        .map(|dir| dir.join("ffmpeg"))
        .find(|candidate| candidate.is_file())
}

/// Streams `expected` frames, each with its index in the clip, into a GIF: each shows until the
/// next (times from the clip's `fps`), the last one frame and `hold_s` longer. Written under a
/// temporary name, renamed into place only when every frame arrived.
fn write_gif(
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
        let gif_error = |e: gif::EncodingError| match e {
            gif::EncodingError::Io(cause) => Error::io(&temporary, cause),
            other => Error::Image(format!("writing the GIF: {other}")),
        };
        let file = std::fs::File::create(&temporary).map_err(|e| Error::io(&temporary, e))?;
        let mut palette = gif_palette::Palette::for_runs(run_colours);
        let mut encoder = gif::Encoder::new(BufWriter::new(file), width, height, palette.rgb())
            .map_err(gif_error)?;
        encoder
            .set_repeat(gif::Repeat::Infinite)
            .map_err(gif_error)?;
        let centiseconds = |k: usize| (k as f64 * 100.0 / fps).round() as u16;
        // Each frame waits for the next, so that the last one can be given the hold.
        let mut pending: Option<(gif::Frame<'static>, usize)> = None;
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
            let gif_frame = gif::Frame {
                width,
                height,
                dispose: gif::DisposalMethod::Keep,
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

/// A fixed 256-colour palette: the scene's flat colours exactly, shading ramps for the Husky's
/// yellow and the greys, and a colour cube for the rest, with a lookup table so indexing a frame
/// is one table read per pixel.
pub mod gif_palette {
    use crate::render::geometry::palette;

    /// Colours that must come out exactly as drawn.
    pub const EXACT: [[u8; 3]; 12] = [
        palette::SKY,
        palette::GROUND,
        palette::PATH,
        palette::GOAL,
        palette::START,
        [230, 25, 75],
        [31, 95, 214],
        [255, 255, 255],
        [0, 0, 0],
        [240, 240, 240],
        [242, 200, 30],
        [20, 20, 24],
    ];

    /// The palette index kept for "unchanged since the previous frame".
    pub const TRANSPARENT: u8 = 255;

    /// The palette and its 6-bit-per-channel lookup table, filled in as the frames need it
    /// (a clip uses a few thousand of its 262,144 bins); a bin not yet looked up holds
    /// [`TRANSPARENT`], which is never a bin's nearest colour.
    pub struct Palette {
        colours: Vec<[u8; 3]>,
        lookup: Vec<u8>,
    }

    impl Default for Palette {
        fn default() -> Self {
            Self::new()
        }
    }

    /// The article's two run colours, whose shades the default palette carries.
    const ARTICLE_RUNS: [[u8; 3]; 2] = [[230, 25, 75], [31, 95, 214]];
    /// Shades kept of each shaded colour.
    const SHADES: u16 = 8;
    /// Runs whose colour gets shades (the chase panels' robots wear theirs); the rest are exact.
    const SHADED_RUNS: usize = 4;

    impl Palette {
        /// The palette for the article's two runs.
        pub fn new() -> Self {
            Self::for_runs(&ARTICLE_RUNS)
        }

        /// A palette with every run colour exact (up to 16), shades of the first four and of
        /// the Husky's yellow and the mud, greys, and a colour cube for the rest.
        pub fn for_runs(run_colours: &[[u8; 3]]) -> Self {
            let mut exact: Vec<[u8; 3]> = EXACT.to_vec();
            for colour in run_colours.iter().take(16) {
                if !exact.contains(colour) {
                    exact.push(*colour);
                }
            }
            let mut colours = exact.clone();
            let shaded = [[242u8, 200, 30], palette::MUD]
                .into_iter()
                .chain(run_colours.iter().take(SHADED_RUNS).copied());
            for base in shaded {
                for i in 1..=SHADES {
                    colours.push(base.map(|c| (u16::from(c) * i / SHADES) as u8));
                }
            }
            // Greys for the walls, chassis, tyres and ground grid.
            for i in 0..32u16 {
                let v = (i * 255 / 31) as u8;
                colours.push([v, v, v]);
            }
            // A 5 × 5 × 5 colour cube for everything else.
            for r in 0..5u16 {
                for g in 0..5u16 {
                    for b in 0..5u16 {
                        colours.push([
                            (r * 255 / 4) as u8,
                            (g * 255 / 4) as u8,
                            (b * 255 / 4) as u8,
                        ]);
                    }
                }
            }
            colours.truncate(usize::from(TRANSPARENT));
            colours.resize(usize::from(TRANSPARENT), [0, 0, 0]);
            // The transparent slot: never the nearest colour of anything.
            colours.push([255, 0, 255]);
            let mut lookup = vec![TRANSPARENT; 1 << 18];
            // A bin holding an exact colour maps to that colour.
            for (index, colour) in exact.iter().enumerate() {
                lookup[bin_of(*colour)] = index as u8;
            }
            Palette { colours, lookup }
        }

        /// The palette index of a pixel: its bin's nearest colour (by the bin's centre).
        #[inline]
        fn index_of(&mut self, p: &[u8]) -> u8 {
            let bin = bin_of([p[0], p[1], p[2]]);
            match self.lookup[bin] {
                TRANSPARENT => self.look_up(bin),
                known => known,
            }
        }

        #[cold]
        fn look_up(&mut self, bin: usize) -> u8 {
            let centre = [(bin >> 12) & 63, (bin >> 6) & 63, bin & 63].map(|c| (c * 4 + 2) as i32);
            let index = nearest(&self.colours[..usize::from(TRANSPARENT)], centre) as u8;
            self.lookup[bin] = index;
            index
        }

        /// The palette as the GIF's global colour table.
        pub fn rgb(&self) -> &[u8] {
            bytemuck::cast_slice(&self.colours)
        }

        /// The colour of palette entry `index`.
        pub fn colour(&self, index: u8) -> [u8; 3] {
            self.colours[usize::from(index)]
        }

        /// RGBA pixels → palette indices.
        pub fn index_frame(&mut self, rgba: &[u8]) -> Vec<u8> {
            rgba.chunks_exact(4).map(|p| self.index_of(p)).collect()
        }

        /// RGBA pixels → palette indices, with [`TRANSPARENT`] where a pixel's index is the
        /// one in `previous`; `previous` becomes this frame's indices. No pixel's index is
        /// [`TRANSPARENT`], so a `previous` of all [`TRANSPARENT`] gives every pixel's index.
        pub fn index_changes(&mut self, rgba: &[u8], previous: &mut [u8]) -> Vec<u8> {
            rgba.chunks_exact(4)
                .zip(previous)
                .map(|(p, before)| {
                    let now = self.index_of(p);
                    if now == *before {
                        TRANSPARENT
                    } else {
                        *before = now;
                        now
                    }
                })
                .collect()
        }
    }

    fn bin_of([r, g, b]: [u8; 3]) -> usize {
        (usize::from(r >> 2) << 12) | (usize::from(g >> 2) << 6) | usize::from(b >> 2)
    }

    fn nearest(colours: &[[u8; 3]], target: [i32; 3]) -> usize {
        let mut best = (i32::MAX, 0);
        for (i, c) in colours.iter().enumerate() {
            let d: i32 = (0..3)
                .map(|k| {
                    let e = i32::from(c[k]) - target[k];
                    e * e
                })
                .sum();
            if d < best.0 {
                best = (d, i);
            }
        }
        best.1
    }

    #[cfg(test)]
    mod tests {
        use super::*;

        #[test]
        fn exact_colours_stay_exact() {
            let mut palette = Palette::new();
            assert_eq!(palette.rgb().len(), 256 * 3);
            for colour in EXACT {
                let index = palette.index_frame(&[colour[0], colour[1], colour[2], 255])[0];
                assert_eq!(palette.colour(index), colour);
            }
        }

        #[test]
        fn every_run_colour_is_exact() {
            let runs = crate::scenario::RUN_PALETTE;
            let mut palette = Palette::for_runs(&runs);
            for colour in runs.iter().chain(&EXACT) {
                let index = palette.index_frame(&[colour[0], colour[1], colour[2], 255])[0];
                assert_eq!(palette.colour(index), *colour);
            }
        }

        #[test]
        fn unchanged_pixels_become_transparent() {
            let mut palette = Palette::new();
            let first = [palette::SKY, palette::GROUND, [100, 50, 200]]
                .map(|[r, g, b]| [r, g, b, 255])
                .concat();
            let mut previous = vec![TRANSPARENT; 3];
            // Against no previous frame, every pixel is its own index.
            assert_eq!(
                palette.index_changes(&first, &mut previous),
                palette.index_frame(&first)
            );
            let second = [palette::SKY, palette::PATH, [100, 50, 200]]
                .map(|[r, g, b]| [r, g, b, 255])
                .concat();
            let changes = palette.index_changes(&second, &mut previous);
            assert_eq!(changes[0], TRANSPARENT);
            assert_eq!(palette.colour(changes[1]), palette::PATH);
            assert_eq!(changes[2], TRANSPARENT);
            assert_eq!(previous, palette.index_frame(&second));
        }

        #[test]
        fn nothing_maps_to_the_transparent_slot() {
            let mut palette = Palette::new();
            let all: Vec<u8> = (0..=255u8).flat_map(|v| [v, 255 - v, v / 2, 255]).collect();
            assert!(palette.index_frame(&all).iter().all(|&i| i != TRANSPARENT));
        }

        #[test]
        fn other_colours_land_close() {
            let mut palette = Palette::new();
            for colour in [[100u8, 50, 200], [12, 240, 90], [128, 128, 128]] {
                let index = palette.index_frame(&[colour[0], colour[1], colour[2], 255])[0];
                let got = palette.colour(index);
                let error: i32 = (0..3)
                    .map(|k| (i32::from(got[k]) - i32::from(colour[k])).abs())
                    .max()
                    .unwrap();
                assert!(error <= 40, "{colour:?} → {got:?}");
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn frame_counts_follow_speed_and_fps() {
        let clip = ClipOptions::default();
        // 59.05 s at 5× and 30 fps: frames 0..=354 play, 60 hold.
        assert_eq!(clip.frame_counts(59.05), (355, 60));
        assert_eq!(clip.frame_counts(0.0), (1, 60));
        let bad = ClipOptions {
            fps: 0.0,
            ..Default::default()
        };
        assert!(bad.validate().unwrap_err().to_string().contains("--fps"));
        let bad = ClipOptions {
            speed: -1.0,
            ..Default::default()
        };
        assert!(bad.validate().unwrap_err().to_string().contains("--speed"));
    }
}
