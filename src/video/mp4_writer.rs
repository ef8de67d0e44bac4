//! The MP4 writer: H.264 encoded in-process by OpenH264 (built from its source by the `openh264`
//! crate) from 4:2:0 frames converted here, muxed by the `mp4` crate, under a temporary name
//! until it finishes.

use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};

use openh264::encoder::{
    Encoder, EncoderConfig, FrameRate, FrameType, IntraFramePeriod, QpRange, RateControlMode,
    UsageType, VuiConfig,
};
use openh264::formats::YUVSource;

use super::*;

/// The track's clock (ticks a second): the usual one for video, fine enough for any frame rate.
const TIMESCALE: u32 = 90_000;

/// The quantiser every frame is coded at: the highest that keeps a frame of the default clip
/// within 2 dB PSNR of what 4:2:0 alone leaves of it (27 falls 2.2 dB short; measured in
/// docs/rendering.md, `pathreel bench render` prints it).
pub const MP4_QP: u8 = 26;

/// A keyframe at least this often (seconds), so a player seeks a long clip without decoding it
/// from the start (every 2 s made the default clip 7 % larger).
const KEYFRAME_EVERY_S: f64 = 10.0;

/// The MP4 of a clip as its frames come: each converted to 4:2:0, encoded by OpenH264 and written
/// as a sample; the track is added with the first frame's parameter sets.
pub(super) struct Mp4Encoder {
    encoder: Encoder,
    writer: mp4::Mp4Writer<BufWriter<File>>,
    track_added: bool,
    planes: Yuv420,
    fps: f64,
    /// Frames written so far.
    frames: u64,
    /// Copies of the last frame to add at the end.
    hold_frames: usize,
    temporary: PathBuf,
    target: PathBuf,
}

impl Mp4Encoder {
    /// An MP4 of `width` × `height` frames (sides rounded up to even) at `fps`, which will end
    /// with `hold_frames` copies of the last one.
    pub(super) fn start(
        target: &Path,
        (width, height): (u32, u32),
        fps: f64,
        hold_frames: usize,
    ) -> Result<Self> {
        let temporary = temporary_path(target);
        let keyframes = (KEYFRAME_EVERY_S * fps).round().max(1.0) as u32;
        let config = EncoderConfig::new()
            // OpenH264's screen-content modes fail on these frames (an encoder error at the
            // first); the camera one codes the scenes' flat colours and lines well.
            .usage_type(UsageType::CameraVideoRealTime)
            // No bitrate to hit: every frame at MP4_QP (the buffer-based mode keeps to the QP
            // range and, unlike the bitrate modes, wants no frames skipped).
            .rate_control_mode(RateControlMode::Bufferbased)
            .qp(QpRange::new(MP4_QP, MP4_QP))
            .max_frame_rate(FrameRate::from_hz(fps as f32))
            .skip_frames(false)
            .intra_frame_period(IntraFramePeriod::from_num_frames(keyframes))
            .num_threads(1)
            .complexity(openh264::encoder::Complexity::Low)
            .scene_change_detect(false)
            .adaptive_quantization(false)
            .background_detection(false)
            // The stream says how its colours were converted, so players show the rendered ones.
            .vui(VuiConfig::bt709());
        let encoder = Encoder::with_api_config(openh264::OpenH264API::from_source(), config)
            .map_err(|e| Error::Render(format!("starting the H.264 encoder: {e}")))?;
        let file = File::create(&temporary).map_err(|e| Error::io(&temporary, e))?;
        let mp4_config = mp4::Mp4Config {
            major_brand: str::parse("isom").map_err(mp4_error(&temporary))?,
            minor_version: 512,
            compatible_brands: ["isom", "iso2", "avc1", "mp41"]
                .iter()
                .map(|b| str::parse(b))
                .collect::<std::result::Result<_, _>>()
                .map_err(mp4_error(&temporary))?,
            timescale: 1000,
        };
        let writer = mp4::Mp4Writer::write_start(BufWriter::new(file), &mp4_config)
            .map_err(mp4_error(&temporary))?;
        Ok(Mp4Encoder {
            encoder,
            writer,
            track_added: false,
            planes: Yuv420::new(width, height),
            fps,
            frames: 0,
            hold_frames,
            temporary,
            target: target.to_path_buf(),
        })
    }

    pub(super) fn write(&mut self, frame: &Frame) -> Result<()> {
        self.planes.convert(frame)?;
        self.encode_planes()
    }

    /// Encodes the planes as they are into the next sample.
    fn encode_planes(&mut self) -> Result<()> {
        let stream = self
            .encoder
            .encode(&self.planes)
            .map_err(|e| Error::Render(format!("encoding an MP4 frame: {e}")))?;
        let is_sync = matches!(stream.frame_type(), FrameType::IDR | FrameType::I);
        let (mut sps, mut pps, mut sample) = (None, None, Vec::new());
        for layer in (0..stream.num_layers()).filter_map(|i| stream.layer(i)) {
            for nal in (0..layer.nal_count()).filter_map(|i| layer.nal_unit(i)) {
                let nal = without_start_code(nal);
                match nal.first().map(|b| b & 0x1f) {
                    Some(7) => sps = Some(nal.to_vec()),
                    Some(8) => pps = Some(nal.to_vec()),
                    Some(_) => {
                        // A sample holds its NAL units each after its length (AVCC).
                        sample.extend_from_slice(&(nal.len() as u32).to_be_bytes());
                        sample.extend_from_slice(nal);
                    }
                    None => {}
                }
            }
        }
        if !self.track_added {
            let (Some(seq_param_set), Some(pic_param_set)) = (sps, pps) else {
                return Err(Error::Render(
                    "the H.264 encoder's first frame has no parameter sets".into(),
                ));
            };
            let (width, height) = self.planes.size();
            self.writer
                .add_track(&mp4::TrackConfig {
                    track_type: mp4::TrackType::Video,
                    timescale: TIMESCALE,
                    language: "und".into(),
                    media_conf: mp4::MediaConfig::AvcConfig(mp4::AvcConfig {
                        width: width as u16,
                        height: height as u16,
                        seq_param_set,
                        pic_param_set,
                    }),
                })
                .map_err(mp4_error(&self.temporary))?;
            self.track_added = true;
        }
        let (start, end) = (self.tick(self.frames), self.tick(self.frames + 1));
        self.writer
            .write_sample(
                1,
                &mp4::Mp4Sample {
                    start_time: start,
                    duration: (end - start) as u32,
                    rendering_offset: 0,
                    is_sync,
                    bytes: sample.into(),
                },
            )
            .map_err(mp4_error(&self.temporary))?;
        self.frames += 1;
        Ok(())
    }

    /// When frame `k` starts, in track ticks (rounded, so no error piles up).
    fn tick(&self, k: u64) -> u64 {
        (k as f64 * f64::from(TIMESCALE) / self.fps).round() as u64
    }

    /// Adds the hold, finishes the file, and renames the MP4 into place.
    pub(super) fn finish(mut self) -> Result<PathBuf> {
        if self.frames > 0 {
            for _ in 0..self.hold_frames {
                self.encode_planes()?;
            }
        }
        let written = self
            .writer
            .write_end()
            .map_err(mp4_error(&self.temporary))
            .and_then(|()| {
                let file = self
                    .writer
                    .into_writer()
                    .into_inner()
                    .map_err(|e| Error::io(&self.temporary, e.into_error()))?;
                file.sync_all().map_err(|e| Error::io(&self.temporary, e))
            });
        if let Err(e) = written {
            let _ = std::fs::remove_file(&self.temporary);
            return Err(e);
        }
        std::fs::rename(&self.temporary, &self.target).map_err(|e| Error::io(&self.target, e))?;
        Ok(self.target)
    }

    /// Removes the partial file.
    pub(super) fn abandon(self) {
        let _ = std::fs::remove_file(&self.temporary);
    }
}

/// A NAL unit without the Annex B start code the encoder puts before it.
fn without_start_code(nal: &[u8]) -> &[u8] {
    let zeros = nal.iter().take_while(|&&b| b == 0).count();
    if zeros >= 2 && nal.get(zeros) == Some(&1) {
        &nal[zeros + 1..]
    } else {
        nal
    }
}

/// The muxer's errors: the file's own I/O failures are I/O errors naming it (a full disk), the
/// rest are failures to render.
fn mp4_error(path: &Path) -> impl Fn(mp4::Error) -> Error + '_ {
    move |e| match e {
        mp4::Error::IoError(cause) => Error::io(path, cause),
        other => Error::Render(format!("writing the MP4 {}: {other}", path.display())),
    }
}

/// A frame as the MP4 encoder reads it, `yuv420p`: BT.709 limited-range YCbCr, the chroma halved
/// both ways, the sides rounded up to even (4:2:0 wants them so) by repeating the last column
/// and row.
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

    fn luma_len(&self) -> usize {
        self.width as usize * self.height as usize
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

    /// The planes back to RGBA (the frame a lossless 4:2:0 stream would show): what the
    /// chroma's halving alone costs a frame.
    pub fn to_frame(&self) -> Result<Frame> {
        super::mp4_reader::rgba_of(self)
    }
}

impl YUVSource for Yuv420 {
    fn dimensions(&self) -> (usize, usize) {
        (self.width as usize, self.height as usize)
    }

    fn strides(&self) -> (usize, usize, usize) {
        let (w, half) = (self.width as usize, self.width as usize / 2);
        (w, half, half)
    }

    fn y(&self) -> &[u8] {
        &self.bytes[..self.luma_len()]
    }

    fn u(&self) -> &[u8] {
        let luma = self.luma_len();
        &self.bytes[luma..luma + luma / 4]
    }

    fn v(&self) -> &[u8] {
        let luma = self.luma_len();
        &self.bytes[luma + luma / 4..]
    }
}
