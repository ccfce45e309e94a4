//! The page's secret: 128 random bits from the operating system, as 32 hex digits, and a
//! comparison that takes the same time wherever the first difference is.

/// Random bytes in a token (128 bits).
const TOKEN_BYTES: usize = 16;

/// A new token: [`TOKEN_BYTES`] bytes from the operating system's random source
/// (`getrandom`), as lower-case hex.
pub(crate) fn new_token() -> std::io::Result<String> {
    let mut bytes = [0u8; TOKEN_BYTES];
    getrandom::fill(&mut bytes).map_err(|e| std::io::Error::other(e.to_string()))?;
    Ok(bytes.iter().map(|b| format!("{b:02x}")).collect())
}

/// Whether `given` equals `token`, in a time that depends only on their lengths.
pub(crate) fn matches(given: &str, token: &str) -> bool {
    given.len() == token.len()
        && given
            .bytes()
            .zip(token.bytes())
            .fold(0u8, |acc, (a, b)| acc | (a ^ b))
            == 0
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tokens_are_32_hex_digits_and_differ() {
        let a = new_token().unwrap();
        let b = new_token().unwrap();
        assert_eq!(a.len(), 32);
        assert!(a.bytes().all(|c| c.is_ascii_hexdigit()), "{a}");
        assert_ne!(a, b);
    }

    #[test]
    fn only_the_same_token_matches() {
        let t = "0123456789abcdef0123456789abcdef";
        assert!(matches(t, t));
        assert!(!matches("0123456789abcdef0123456789abcdee", t));
        assert!(!matches("0123456789abcdef", t));
        assert!(!matches("", t));
    }
}
