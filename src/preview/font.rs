//! A 5 × 7 pixel font for the few characters a contact sheet's labels use: digits, `.`, `s`,
//! `t`, `=` and space.

/// Each glyph as 7 rows of 5 bits, most significant bit on the left.
fn glyph(c: char) -> Option<[u8; 7]> {
    Some(match c {
        '0' => [0x0E, 0x11, 0x13, 0x15, 0x19, 0x11, 0x0E],
        '1' => [0x04, 0x0C, 0x04, 0x04, 0x04, 0x04, 0x0E],
        '2' => [0x0E, 0x11, 0x01, 0x02, 0x04, 0x08, 0x1F],
        '3' => [0x1F, 0x02, 0x04, 0x02, 0x01, 0x11, 0x0E],
        '4' => [0x02, 0x06, 0x0A, 0x12, 0x1F, 0x02, 0x02],
        '5' => [0x1F, 0x10, 0x1E, 0x01, 0x01, 0x11, 0x0E],
        '6' => [0x06, 0x08, 0x10, 0x1E, 0x11, 0x11, 0x0E],
        '7' => [0x1F, 0x01, 0x02, 0x04, 0x08, 0x08, 0x08],
        '8' => [0x0E, 0x11, 0x11, 0x0E, 0x11, 0x11, 0x0E],
        '9' => [0x0E, 0x11, 0x11, 0x0F, 0x01, 0x02, 0x0C],
        '.' => [0x00, 0x00, 0x00, 0x00, 0x00, 0x0C, 0x0C],
        's' => [0x00, 0x00, 0x0E, 0x10, 0x0E, 0x01, 0x1E],
        't' => [0x08, 0x08, 0x1C, 0x08, 0x08, 0x09, 0x06],
        '=' => [0x00, 0x00, 0x1F, 0x00, 0x1F, 0x00, 0x00],
        ' ' => [0; 7],
        _ => return None,
    })
}

/// Pixels covered by `text` drawn at `scale` with its top-left at (x, y): calls `set` for
/// each. Characters the font lacks are skipped as spaces.
pub(crate) fn draw(text: &str, x: u32, y: u32, scale: u32, mut set: impl FnMut(u32, u32)) {
    for (k, c) in text.chars().enumerate() {
        let rows = glyph(c).unwrap_or([0; 7]);
        let left = x + k as u32 * 6 * scale;
        for (r, bits) in rows.iter().enumerate() {
            for col in 0..5 {
                if bits & (0x10 >> col) != 0 {
                    for dy in 0..scale {
                        for dx in 0..scale {
                            set(left + col * scale + dx, y + r as u32 * scale + dy);
                        }
                    }
                }
            }
        }
    }
}

/// The width in pixels of `text` drawn at `scale`.
pub(crate) fn width(text: &str, scale: u32) -> u32 {
    (text.chars().count() as u32 * 6).saturating_sub(1) * scale
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_one_is_drawn_where_its_bits_are() {
        let mut pixels = Vec::new();
        draw("1", 10, 20, 1, |x, y| pixels.push((x, y)));
        // Its stem: column 2 of rows 0 to 6, and a foot of three.
        assert!((0..7).all(|r| pixels.contains(&(12, 20 + r))));
        assert_eq!(pixels.len(), 7 + 1 + 2);
        assert_eq!(width("1", 1), 5);
        assert_eq!(width("0.50 s", 2), (6 * 6 - 1) * 2);
    }
}
