//! `file:` URIs as FMI 2.0 passes them: `fmi2Instantiate`'s
//! `fmuResourceLocation` is "an URI according to the IETF RFC 3986 syntax"
//! (FMI 2.0.4 section 2.1.6), in practice `file:///` and the absolute path of
//! the FMU's `resources` folder. One encoder for the importer (`cosim`) and
//! one decoder for the exporter (`fmu-export`), so both sides agree.
//!
//! Encoding ([`path_to_file_uri`]): every byte of the path (UTF-8 on most
//! systems; the raw bytes on Unix) is written as itself when it is an RFC
//! 3986 *unreserved* character (`A-Z a-z 0-9 - . _ ~`) or the segment
//! separator `/`, and as `%XX` (upper-case hex) otherwise: a space is `%20`,
//! `%` is `%25`, `#` is `%23`, `é` is `%C3%A9`. Encoding the sub-delimiters
//! (`!$&'()*+,;=`, `:` and `@`) too, which RFC 3986 permits in a path, is
//! what Python's `pathlib.Path.as_uri` (and so fmpy) does: an FMU that works
//! with fmpy receives the same text from us. The authority is empty
//! (`file:///path`), the form FMI's examples and the Reference FMUs expect.
//!
//! Decoding ([`file_uri_to_path`]) accepts `file:///p`, `file://localhost/p`
//! and `file:/p`, and decodes every `%XX`; anything else (another scheme, a
//! remote host, a malformed escape) is `None`.
//!
//! Architecture invariant (the crate's): no I/O, no panics.

use std::path::{Path, PathBuf};

/// Whether byte `b` stands for itself in an encoded path.
fn is_unreserved(b: u8) -> bool {
    b.is_ascii_alphanumeric() || matches!(b, b'-' | b'.' | b'_' | b'~')
}

/// The bytes of a path (its OS bytes on Unix, UTF-8 elsewhere), with `/` separators.
fn path_bytes(path: &Path) -> Vec<u8> {
    #[cfg(unix)]
    {
        use std::os::unix::ffi::OsStrExt;
        path.as_os_str().as_bytes().to_vec()
    }
    #[cfg(not(unix))]
    {
        // `C:\a b` -> `/C:/a b`: the drive letter's `:` stays (see below).
        let s = path.to_string_lossy().replace('\\', "/");
        if s.starts_with('/') { s.into_bytes() } else { format!("/{s}").into_bytes() }
    }
}

/// The `file:///...` URI of the absolute path `path`, percent-encoded per RFC 3986
/// (see the module docs). A relative path gives a URI of that relative path
/// (callers pass absolute ones).
///
/// ```
/// use fmi_schema::uri::path_to_file_uri;
/// use std::path::Path;
/// assert_eq!(path_to_file_uri(Path::new("/tmp/cache%41dir/a b#1/resources")),
///            "file:///tmp/cache%2541dir/a%20b%231/resources");
/// ```
pub fn path_to_file_uri(path: &Path) -> String {
    let bytes = path_bytes(path);
    let mut out = String::with_capacity(8 + bytes.len());
    out.push_str("file://");
    for (i, &b) in bytes.iter().enumerate() {
        let drive_colon = cfg!(windows) && i == 2 && b == b':';
        if is_unreserved(b) || b == b'/' || drive_colon {
            out.push(b as char);
        } else {
            out.push('%');
            out.push(char::from(b"0123456789ABCDEF"[(b >> 4) as usize]));
            out.push(char::from(b"0123456789ABCDEF"[(b & 15) as usize]));
        }
    }
    out
}

/// The local path of a `file:` URI (`file:///a/b%20c` -> `/a/b c`); `None`
/// for another scheme, a remote host, or a `%` not followed by two hex digits.
pub fn file_uri_to_path(uri: &str) -> Option<PathBuf> {
    let rest = uri.strip_prefix("file:")?;
    let path = match rest.strip_prefix("//") {
        // file://authority/path: only an empty authority or `localhost` is local.
        Some(auth_path) => {
            let slash = auth_path.find('/')?;
            let host = &auth_path[..slash];
            if !(host.is_empty() || host.eq_ignore_ascii_case("localhost")) {
                return None;
            }
            &auth_path[slash..]
        }
        None if rest.starts_with('/') => rest,
        None => return None,
    };
    let bytes = path.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while i < bytes.len() {
        if bytes[i] == b'%' {
            let hex = bytes.get(i + 1..i + 3)?;
            let digit = |c: u8| (c as char).to_digit(16);
            out.push((digit(hex[0])? * 16 + digit(hex[1])?) as u8);
            i += 3;
        } else {
            out.push(bytes[i]);
            i += 1;
        }
    }
    #[cfg(unix)]
    {
        use std::os::unix::ffi::OsStringExt;
        Some(PathBuf::from(std::ffi::OsString::from_vec(out)))
    }
    #[cfg(not(unix))]
    {
        let s = String::from_utf8(out).ok()?;
        // `/C:/x` -> `C:/x`
        let s = match s.as_bytes() {
            [b'/', d, b':', ..] if d.is_ascii_alphabetic() => s[1..].to_string(),
            _ => s,
        };
        Some(PathBuf::from(s))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    // Expected URIs written by hand from RFC 3986 (sections 2.1-2.4: `%` HEXDIG
    // HEXDIG of each UTF-8 byte, upper case), not produced by this encoder.
    #[cfg(unix)]
    #[test]
    fn encodes_reserved_and_non_ascii_characters() {
        let cases = [
            ("/plain/path_1-2.3~x/resources", "file:///plain/path_1-2.3~x/resources"),
            ("/a b/resources", "file:///a%20b/resources"),
            ("/cache%41dir/resources", "file:///cache%2541dir/resources"),
            ("/x#y/z?q", "file:///x%23y/z%3Fq"),
            ("/caf\u{e9}/\u{6f22}", "file:///caf%C3%A9/%E6%BC%A2"),
            ("/a+b,c;d=e!f$g&h'i(j)k*l:m@n", "file:///a%2Bb%2Cc%3Bd%3De%21f%24g%26h%27i%28j%29k%2Al%3Am%40n"),
            ("/\"<>\\^`{|}[]", "file:///%22%3C%3E%5C%5E%60%7B%7C%7D%5B%5D"),
        ];
        for (path, uri) in cases {
            assert_eq!(path_to_file_uri(Path::new(path)), uri, "{path}");
            assert_eq!(file_uri_to_path(uri).unwrap(), Path::new(path), "{uri}");
        }
    }

    #[cfg(unix)]
    #[test]
    fn encodes_bytes_that_are_not_utf8() {
        use std::os::unix::ffi::OsStrExt;
        let p = Path::new(std::ffi::OsStr::from_bytes(b"/x\xff y"));
        assert_eq!(path_to_file_uri(p), "file:///x%FF%20y");
        assert_eq!(file_uri_to_path("file:///x%FF%20y").unwrap(), p);
    }

    #[cfg(unix)]
    #[test]
    fn decodes_the_forms_fmi_importers_pass() {
        assert_eq!(file_uri_to_path("file:///a/b%20c/res").unwrap(), Path::new("/a/b c/res"));
        assert_eq!(file_uri_to_path("file://localhost/a/b").unwrap(), Path::new("/a/b"));
        assert_eq!(file_uri_to_path("file:/x/y").unwrap(), Path::new("/x/y"));
        // lower-case hex and an escape at the very end
        assert_eq!(file_uri_to_path("file:///a%2fb%41").unwrap(), Path::new("/a/bA"));
        assert_eq!(file_uri_to_path("http://x/y"), None);
        assert_eq!(file_uri_to_path("file://server/share"), None);
        assert_eq!(file_uri_to_path("file:///bad%4"), None);
        assert_eq!(file_uri_to_path("file:///bad%zz"), None);
        assert_eq!(file_uri_to_path("file:relative"), None);
    }
}
