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
//! report, which embeds four such figures, would pass its 3 MB bound).

/// zlib-rs's compression level (1 fastest .. 9 smallest); see the module docs.
const LEVEL: i32 = 4;

/// Encodes `rgb` (`width * height * 3` bytes, rows top to bottom) as a PNG file.
///
/// Errors: deflate's own (none expected: the output buffer has room for any input).
pub(crate) fn encode_rgb(width: u32, height: u32, rgb: &[u8]) -> Result<Vec<u8>, String> {
    let stride = width as usize * 3;
    debug_assert_eq!(rgb.len(), stride * height as usize);
    let mut raw = vec![0u8; (stride + 1) * height as usize];
    for (out, row) in raw
        .chunks_exact_mut(stride + 1)
        .zip(rgb.chunks_exact(stride))
    {
        // Filter type 0 is the byte already there.
        out[1..].copy_from_slice(row);
    }
    let mut idat = vec![0u8; zlib_rs::compress_bound(raw.len())];
    let (packed, rc) = zlib_rs::compress_slice(&mut idat, &raw, zlib_rs::DeflateConfig::new(LEVEL));
    if rc != zlib_rs::ReturnCode::Ok {
        return Err(format!("deflate failed ({rc:?})"));
    }
    let packed = packed.len();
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

/// CRC-32 (IEEE 802.3, reflected polynomial 0xEDB88320) as PNG requires, a byte at a time
/// from a table of the 256 byte remainders.
fn crc32(bytes: &[u8]) -> u32 {
    const TABLE: [u32; 256] = {
        let mut t = [0u32; 256];
        let mut i = 0;
        while i < 256 {
            let mut crc = i as u32;
            let mut k = 0;
            while k < 8 {
                let mask = (crc & 1).wrapping_neg();
                crc = (crc >> 1) ^ (0xedb8_8320 & mask);
                k += 1;
            }
            t[i] = crc;
            i += 1;
        }
        t
    };
    let mut crc = 0xffff_ffffu32;
    for &b in bytes {
        crc = (crc >> 8) ^ TABLE[((crc ^ u32::from(b)) & 0xff) as usize];
    }
    !crc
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
        let (w, h) = (37u32, 11u32);
        let rgb: Vec<u8> = (0..w * h * 3).map(|i| (i * 7 % 251) as u8).collect();
        let bytes = encode_rgb(w, h, &rgb).expect("encodes");
        let decoder = png::Decoder::new(std::io::Cursor::new(bytes));
        let mut reader = decoder.read_info().expect("valid header");
        let mut buf = vec![0; reader.output_buffer_size().expect("a PNG of our own size")];
        let info = reader.next_frame(&mut buf).expect("valid data");
        assert_eq!((info.width, info.height), (w, h));
        assert_eq!(info.color_type, png::ColorType::Rgb);
        assert_eq!(&buf[..info.buffer_size()], &rgb[..]);
    }
}
