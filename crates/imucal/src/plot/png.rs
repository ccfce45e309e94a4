//! A minimal PNG encoder for 8-bit RGB images (the renderer's pixel buffer).
//!
//! Layout (PNG specification, ISO/IEC 15948): the 8-byte signature, an `IHDR` chunk (width,
//! height, bit depth 8, colour type 2 = RGB), one `IDAT` chunk with the zlib-compressed
//! scanlines, each prefixed by filter type 0 ("None": the bytes as they are), and `IEND`.
//! Every chunk is length, type, data and the CRC-32 of type and data.
//!
//! Why "None" and zlib-rs at level 4: a plot repeats the same few colours (white background,
//! anti-aliased lines and markers), which LZ77 finds as they are; differencing them ("Sub")
//! made the built-in lab's tumble figure 12 % larger. Measured on that 1500 x 1800 figure
//! (8.1 MB of scanlines): `miniz_oxide` level 3 with "Sub" (the previous encoder) 427 KB in
//! 115 ms; zlib-rs level 4 with "None" 395 KB in 85 ms; level 2 500 KB in 50 ms (the built-in
//! report, which embeds four such figures, would pass its 3 MB bound). Also tried on it (17 Dec,
//! loaded machine, one core): "Up" 442 KB, level 3 447 KB, both no faster than level 4; level 1
//! 700 KB in a third of the time, which takes the report over 3 MB.

/// zlib-rs's compression level (1 fastest .. 9 smallest); see the module docs.
const LEVEL: i32 = 4;

/// Encodes `rgb` (`width * height * 3` bytes, rows top to bottom) as a PNG file.
///
/// Errors: deflate's own (none expected: the output buffer has room for any input).
pub(crate) fn encode_rgb(width: u32, height: u32, rgb: &[u8]) -> Result<Vec<u8>, String> {
    let stride = width as usize * 3;
    debug_assert_eq!(rgb.len(), stride * height as usize);
    // The scanlines go to deflate a row at a time, each after its filter byte (type 0: the
    // bytes as they are), so no filtered copy of the image is made (8 MB for the tumble).
    let total = (stride + 1) * height as usize;
    let mut idat = vec![0u8; zlib_rs::compress_bound(total)];
    let mut z = zlib_rs::Deflate::new(LEVEL, true, 15);
    let mut feed = |input: &[u8], flush: zlib_rs::DeflateFlush| -> Result<(), String> {
        let mut done = 0;
        loop {
            let (read, written) = (z.total_in(), z.total_out());
            let status = z
                .compress(&input[done..], &mut idat[written as usize..], flush)
                .map_err(|e| format!("deflate failed ({e:?})"))?;
            done += (z.total_in() - read) as usize;
            let ended = status == zlib_rs::Status::StreamEnd;
            if done == input.len() && (ended || flush != zlib_rs::DeflateFlush::Finish) {
                return Ok(());
            }
            if z.total_in() == read && z.total_out() == written {
                return Err("deflate made no progress".into());
            }
        }
    };
    for row in rgb.chunks_exact(stride) {
        feed(&[0], zlib_rs::DeflateFlush::NoFlush)?;
        feed(row, zlib_rs::DeflateFlush::NoFlush)?;
    }
    feed(&[], zlib_rs::DeflateFlush::Finish)?;
    let packed = z.total_out() as usize;
    idat.truncate(packed);

    let mut out = Vec::with_capacity(idat.len() + 64);
    out.extend_from_slice(&[0x89, b'P', b'N', b'G', 0x0d, 0x0a, 0x1a, 0x0a]);
    let mut ihdr = Vec::with_capacity(13);
    ihdr.extend_from_slice(&width.to_be_bytes());
    ihdr.extend_from_slice(&height.to_be_bytes());
    ihdr.extend_from_slice(&[8, 2, 0, 0, 0]);
    chunk(&mut out, b"IHDR", &ihdr);
    chunk(&mut out, b"IDAT", &idat);
    chunk(&mut out, b"IEND", &[]);
    Ok(out)
}

fn chunk(out: &mut Vec<u8>, kind: &[u8; 4], data: &[u8]) {
    out.extend_from_slice(&(data.len() as u32).to_be_bytes());
    let start = out.len();
    out.extend_from_slice(kind);
    out.extend_from_slice(data);
    let crc = crc32(&out[start..]);
    out.extend_from_slice(&crc.to_be_bytes());
}

/// CRC-32 (IEEE 802.3, reflected polynomial 0xEDB88320) as PNG requires: zlib-rs's, folded
/// with carry-less multiplication where the processor has it.
fn crc32(bytes: &[u8]) -> u32 {
    zlib_rs::crc32::crc32(0, bytes)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn crc32_matches_the_standard_check_value() {
        // The check value of CRC-32/ISO-HDLC for "123456789".
        assert_eq!(crc32(b"123456789"), 0xcbf4_3926);
    }

    /// An independent decoder (the `png` crate) reads back exactly the pixels we wrote.
    #[test]
    fn png_crate_decodes_our_pixels() {
        for (w, h) in [(37u32, 11u32), (1500, 700)] {
            // The large one is a plot's: mostly white, with noisy rows.
            let rgb: Vec<u8> = (0..w * h * 3)
                .map(|i| {
                    if w < 100 || (i / (3 * w)) % 9 == 0 {
                        (i * 7 % 251) as u8
                    } else {
                        255
                    }
                })
                .collect();
            decodes_to(w, h, &rgb);
        }
    }

    fn decodes_to(w: u32, h: u32, rgb: &[u8]) {
        let bytes = encode_rgb(w, h, rgb).expect("encodes");
        let decoder = png::Decoder::new(std::io::Cursor::new(bytes));
        let mut reader = decoder.read_info().expect("valid header");
        let mut buf = vec![0; reader.output_buffer_size().expect("a PNG of our own size")];
        let info = reader.next_frame(&mut buf).expect("valid data");
        assert_eq!((info.width, info.height), (w, h));
        assert_eq!(info.color_type, png::ColorType::Rgb);
        assert!(
            buf[..info.buffer_size()] == rgb[..],
            "{w}x{h} pixels differ"
        );
    }
}
