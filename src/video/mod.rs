//! The comparison clip: numbered PNG frames, an animated GIF and an H.264 MP4, all made in-process.
//!
//! This file holds the clip's options and its frame loop ([`render_clip`]: the renderer on this
//! thread, the PNG, GIF and MP4 writers each on one of their own); the writers are in `gif_writer`
//! (with its palette in [`gif_palette`]) and `mp4_writer`; `mp4_reader` reads an MP4 back
//! ([`decode_mp4`]).

pub mod gif_palette;
mod gif_writer;
mod mp4_reader;
mod mp4_writer;

use gif_writer::write_gif;
pub use mp4_reader::{Mp4Info, chroma_ceiling_psnr, decode_mp4, psnr};
use mp4_writer::Mp4Encoder;
pub use mp4_writer::{MP4_QP, Yuv420};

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
    /// Always: the same as `On`, kept for scripts that say `auto` (the MP4 once needed ffmpeg).
    #[default]
    Auto,
    /// Always.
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
    /// The MP4, unless it was turned off.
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
    // The MP4 is encoded while the frames are drawn, on a writer thread of its own.
    let mut encoder = match clip.mp4 {
        Mp4::Auto | Mp4::On => Some(Mp4Encoder::start(
            &mp4_path,
            (width, height),
            clip.fps,
            holding,
        )?),
        Mp4::Off => None,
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
                // The encoder repeats the last frame for the hold when it finishes.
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

/// Frames a writer may fall behind the finisher.
const WRITER_QUEUE: usize = 6;

/// Lowers the calling thread's priority to nice 10 (Linux; elsewhere nothing), so that the
/// writers take the cores when the adapter leaves one free rather than slowing it down (they
/// have frames queued to fill the gaps). On Linux, nice is a thread's own.
fn yield_to_the_renderer() {
    #[cfg(target_os = "linux")]
    // SAFETY: setpriority only reads its arguments; 0 is the calling thread.
    unsafe {
        libc::setpriority(libc::PRIO_PROCESS, 0, 10);
    }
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
