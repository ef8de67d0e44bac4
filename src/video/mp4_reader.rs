//! A clip's MP4 read back: its samples by the `mp4` crate, decoded by OpenH264's own decoder and
//! converted to RGBA as its tags say (BT.709, limited range), frame by frame. For the tests, the
//! benchmark and anyone checking a clip without a player.

use std::path::Path;

use openh264::decoder::Decoder;
use openh264::formats::YUVSource;

use crate::error::{Error, Result};
use crate::render::Frame;

/// What an MP4 holds, as read back.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Mp4Info {
    /// The video track's sides (pixels; even).
    pub width: u32,
    /// See `width`.
    pub height: u32,
    /// The track's duration (s).
    pub duration_s: f64,
    /// Frames decoded.
    pub frames: usize,
}

/// Decodes every frame of the MP4 at `path`, handing each to `each` with its index, in order.
pub fn decode_mp4(
    path: &Path,
    mut each: impl FnMut(usize, &Frame) -> Result<()>,
) -> Result<Mp4Info> {
    let bad = |what: String| Error::Render(format!("reading the MP4 {}: {what}", path.display()));
    let file = std::fs::File::open(path).map_err(|e| Error::io(path, e))?;
    let size = file.metadata().map_err(|e| Error::io(path, e))?.len();
    let mut reader = mp4::Mp4Reader::read_header(std::io::BufReader::new(file), size)
        .map_err(|e| bad(e.to_string()))?;
    let (id, width, height, duration_s, samples, parameter_sets) = {
        let (&id, track) = reader
            .tracks()
            .iter()
            .next()
            .ok_or_else(|| bad("it has no track".into()))?;
        let sps = track
            .sequence_parameter_set()
            .map_err(|e| bad(e.to_string()))?;
        let pps = track
            .picture_parameter_set()
            .map_err(|e| bad(e.to_string()))?;
        (
            id,
            u32::from(track.width()),
            u32::from(track.height()),
            track.duration().as_secs_f64(),
            track.sample_count(),
            [annex_b(sps), annex_b(pps)].concat(),
        )
    };
    let mut decoder = Decoder::new().map_err(|e| bad(format!("the decoder: {e}")))?;
    let mut frames = 0;
    let mut stream = parameter_sets;
    for sample_id in 1..=samples {
        let sample = reader
            .read_sample(id, sample_id)
            .map_err(|e| bad(e.to_string()))?
            .ok_or_else(|| bad(format!("sample {sample_id} is missing")))?;
        // AVCC: each NAL unit after its 4-byte length; the decoder reads Annex B.
        let mut rest = &sample.bytes[..];
        while let Some((length, tail)) = rest.split_first_chunk::<4>() {
            let length = u32::from_be_bytes(*length) as usize;
            let nal = tail
                .get(..length)
                .ok_or_else(|| bad(format!("sample {sample_id} is cut short")))?;
            stream.extend(annex_b(nal));
            rest = &tail[length..];
        }
        let decoded = decoder
            .decode(&stream)
            .map_err(|e| bad(format!("sample {sample_id}: {e}")))?;
        if let Some(yuv) = decoded {
            each(frames, &rgba_of(&yuv)?)?;
            frames += 1;
        }
        stream.clear();
    }
    let remaining = decoder
        .flush_remaining()
        .map_err(|e| bad(format!("the last frames: {e}")))?;
    for yuv in remaining {
        each(frames, &rgba_of(&yuv)?)?;
        frames += 1;
    }
    Ok(Mp4Info {
        width,
        height,
        duration_s,
        frames,
    })
}

/// A NAL unit with the Annex B start code before it.
fn annex_b(nal: &[u8]) -> Vec<u8> {
    [&[0, 0, 0, 1][..], nal].concat()
}

/// 4:2:0 planes as an RGBA frame, with the clip's matrix and range.
pub(super) fn rgba_of(yuv: &impl YUVSource) -> Result<Frame> {
    let (w, h) = yuv.dimensions();
    let (y_stride, u_stride, v_stride) = yuv.strides();
    let planes = yuvutils_rs::YuvPlanarImage {
        y_plane: yuv.y(),
        y_stride: y_stride as u32,
        u_plane: yuv.u(),
        u_stride: u_stride as u32,
        v_plane: yuv.v(),
        v_stride: v_stride as u32,
        width: w as u32,
        height: h as u32,
    };
    let mut rgba = vec![0; w * h * 4];
    yuvutils_rs::yuv420_to_rgba(
        &planes,
        &mut rgba,
        w as u32 * 4,
        yuvutils_rs::YuvRange::Limited,
        yuvutils_rs::YuvStandardMatrix::Bt709,
    )
    .map_err(|e| Error::Render(format!("converting a decoded frame: {e}")))?;
    Ok(Frame {
        width: w as u32,
        height: h as u32,
        rgba,
    })
}

/// The PSNR (dB) `frame` keeps through 4:2:0 alone, converted there and back as the MP4 is: the
/// ceiling a lossy stream of it can reach.
pub fn chroma_ceiling_psnr(frame: &Frame) -> Result<f64> {
    let mut planes = super::Yuv420::new(frame.width, frame.height);
    planes.convert(frame)?;
    Ok(psnr(frame, &planes.to_frame()?))
}

/// Peak signal-to-noise ratio (dB) of `shown` against `reference` over the reference's pixels
/// (RGB; `shown` may be larger, as a decoded frame padded to even sides is).
pub fn psnr(reference: &Frame, shown: &Frame) -> f64 {
    let (w, h) = (reference.width as usize, reference.height as usize);
    let mut square_sum = 0.0;
    for y in 0..h.min(shown.height as usize) {
        for x in 0..w.min(shown.width as usize) {
            let a = &reference.rgba[(y * w + x) * 4..][..3];
            let b = &shown.rgba[(y * shown.width as usize + x) * 4..][..3];
            for c in 0..3 {
                square_sum += (f64::from(a[c]) - f64::from(b[c])).powi(2);
            }
        }
    }
    let mse = square_sum / (w * h * 3) as f64;
    if mse == 0.0 {
        return f64::INFINITY;
    }
    10.0 * (255.0 * 255.0 / mse).log10()
}
