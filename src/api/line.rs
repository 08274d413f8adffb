//! Reading newline-terminated lines with a length limit, so a peer cannot make us buffer
//! without bound, and the stream stays usable after an oversized line.

use tokio::io::{AsyncBufRead, AsyncBufReadExt};

/// What one call to [`read_line`] found.
#[derive(Debug, PartialEq, Eq)]
pub(crate) enum Line {
    /// A complete line is in the buffer (without its newline; a final line without a
    /// newline before end of stream counts as complete).
    Complete,
    /// A line longer than the limit was read and thrown away, through its newline.
    Oversized {
        /// Length of the discarded line, bytes (without the newline).
        len: usize,
    },
    /// End of stream with nothing pending.
    Eof,
}

/// Reads the next line into `buf` (cleared first), keeping at most `max_len` bytes.
///
/// Cancel safety: not cancel safe (a partly read line is lost); callers read from a task
/// of their own or finish each call.
pub(crate) async fn read_line<R: AsyncBufRead + Unpin>(
    reader: &mut R,
    buf: &mut Vec<u8>,
    max_len: usize,
) -> std::io::Result<Line> {
    buf.clear();
    let mut discarded: Option<usize> = None;
    loop {
        let chunk = reader.fill_buf().await?;
        if chunk.is_empty() {
            return Ok(match discarded {
                Some(len) => Line::Oversized { len },
                None if buf.is_empty() => Line::Eof,
                None => Line::Complete,
            });
        }
        let (part, found_newline) = match chunk.iter().position(|&b| b == b'\n') {
            Some(pos) => (&chunk[..pos], true),
            None => (chunk, false),
        };
        let used = part.len() + usize::from(found_newline);
        match &mut discarded {
            Some(len) => *len += part.len(),
            None if buf.len() + part.len() > max_len => {
                discarded = Some(buf.len() + part.len());
                buf.clear();
            }
            None => buf.extend_from_slice(part),
        }
        reader.consume(used);
        if found_newline {
            return Ok(match discarded {
                Some(len) => Line::Oversized { len },
                None => Line::Complete,
            });
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use tokio::io::BufReader;

    #[tokio::test]
    async fn lines_oversized_lines_and_eof() {
        let data: &[u8] = b"short\n0123456789abc\nok\nlast";
        // A tiny internal buffer makes lines span several fill_buf calls.
        let mut r = BufReader::with_capacity(4, data);
        let mut buf = Vec::new();
        assert_eq!(
            read_line(&mut r, &mut buf, 8).await.unwrap(),
            Line::Complete
        );
        assert_eq!(buf, b"short");
        assert_eq!(
            read_line(&mut r, &mut buf, 8).await.unwrap(),
            Line::Oversized { len: 13 }
        );
        assert!(buf.is_empty());
        assert_eq!(
            read_line(&mut r, &mut buf, 8).await.unwrap(),
            Line::Complete
        );
        assert_eq!(buf, b"ok");
        assert_eq!(
            read_line(&mut r, &mut buf, 8).await.unwrap(),
            Line::Complete
        );
        assert_eq!(buf, b"last");
        assert_eq!(read_line(&mut r, &mut buf, 8).await.unwrap(), Line::Eof);
    }

    #[tokio::test]
    async fn a_line_of_exactly_the_limit_is_kept() {
        let mut r = BufReader::with_capacity(3, &b"12345678\n123456789\n"[..]);
        let mut buf = Vec::new();
        assert_eq!(
            read_line(&mut r, &mut buf, 8).await.unwrap(),
            Line::Complete
        );
        assert_eq!(buf, b"12345678");
        assert_eq!(
            read_line(&mut r, &mut buf, 8).await.unwrap(),
            Line::Oversized { len: 9 }
        );
    }
}
