//! Who may talk to the server: the access token, and the Host and Origin headers.
//!
//! Every path starts with the token (`/TOKEN/`, `/TOKEN/ws`, ...), so relative links and
//! module imports in the page carry it without cookies. It is compared in constant time.
//! The Host header must name the address the server was started on (a DNS-rebinding page
//! reaches the server under its own host name), and an Origin header, when present (a
//! browser always sends one with a WebSocket handshake), must be the server's own.

use subtle::ConstantTimeEq;

/// 128 random bits, hex: the secret in every URL.
pub fn new_token() -> Result<String, String> {
    let mut bytes = [0u8; 16];
    getrandom::fill(&mut bytes).map_err(|e| format!("no random numbers for the token: {e}"))?;
    Ok(bytes.iter().map(|b| format!("{b:02x}")).collect())
}

#[derive(Clone, Debug)]
pub struct Access {
    token: String,
    /// `host:port` values a request's Host header may have; `None`: any (the server was
    /// bound to a wildcard address on purpose).
    hosts: Option<Vec<String>>,
}

impl Access {
    /// Access for a server bound to `bind_host` on `port`.
    pub fn new(token: String, bind_host: &str, port: u16) -> Access {
        let wildcard = matches!(bind_host, "0.0.0.0" | "::" | "[::]");
        let hosts = (!wildcard).then(|| {
            let mut names = vec![bind_host.to_string()];
            if is_loopback(bind_host) {
                names.extend(["127.0.0.1", "localhost", "[::1]"].map(String::from));
            }
            names
                .iter()
                .map(|h| {
                    let h = if h.contains(':') && !h.starts_with('[') {
                        format!("[{h}]")
                    } else {
                        h.clone()
                    };
                    format!("{h}:{port}").to_ascii_lowercase()
                })
                .collect()
        });
        Access { token, hosts }
    }

    pub fn token(&self) -> &str {
        &self.token
    }

    /// Whether the path's first segment is the token; the rest of the path when it is.
    pub fn strip_token<'p>(&self, path: &'p str) -> Option<&'p str> {
        let rest = path.strip_prefix('/')?;
        let (first, tail) = match rest.find('/') {
            Some(i) => (&rest[..i], &rest[i..]),
            None => (rest, ""),
        };
        bool::from(first.as_bytes().ct_eq(self.token.as_bytes())).then_some(tail)
    }

    /// Checks the Host and Origin headers; the reason when refused.
    pub fn check_headers(&self, host: Option<&str>, origin: Option<&str>) -> Result<(), String> {
        let Some(allowed) = &self.hosts else {
            return Ok(());
        };
        let host = host.ok_or("request without a Host header")?;
        let host = host.to_ascii_lowercase();
        if !allowed.contains(&host) {
            return Err(format!("Host '{host}' is not this server's address"));
        }
        if let Some(origin) = origin {
            let own = origin
                .to_ascii_lowercase()
                .strip_prefix("http://")
                .is_some_and(|o| allowed.iter().any(|h| h == o));
            if !own {
                return Err(format!("Origin '{origin}' is not this server's page"));
            }
        }
        Ok(())
    }
}

/// Whether a `--host` value is a loopback address (the safe default).
pub fn is_loopback(host: &str) -> bool {
    let h = host.trim_start_matches('[').trim_end_matches(']');
    h == "localhost"
        || h.parse::<std::net::IpAddr>()
            .is_ok_and(|ip| ip.is_loopback())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn token_and_headers() {
        let t = new_token().unwrap();
        assert_eq!(t.len(), 32);
        assert_ne!(t, new_token().unwrap());
        let a = Access::new(t.clone(), "127.0.0.1", 8123);
        assert_eq!(a.strip_token(&format!("/{t}/ws")), Some("/ws"));
        assert_eq!(a.strip_token(&format!("/{t}")), Some(""));
        assert_eq!(a.strip_token("/wrong/ws"), None);
        assert_eq!(a.strip_token(&format!("/{t}x/ws")), None);
        assert_eq!(a.strip_token("/"), None);
        assert!(a.check_headers(Some("127.0.0.1:8123"), None).is_ok());
        assert!(
            a.check_headers(Some("localhost:8123"), Some("http://localhost:8123"))
                .is_ok()
        );
        assert!(a.check_headers(Some("evil.example:8123"), None).is_err());
        assert!(a.check_headers(Some("127.0.0.1:8124"), None).is_err());
        assert!(a.check_headers(None, None).is_err());
        assert!(
            a.check_headers(Some("127.0.0.1:8123"), Some("http://evil.example"))
                .is_err()
        );
        assert!(
            a.check_headers(Some("127.0.0.1:8123"), Some("null"))
                .is_err()
        );
        let any = Access::new(t, "0.0.0.0", 80);
        assert!(any.check_headers(Some("whatever:80"), None).is_ok());
        assert!(is_loopback("::1") && is_loopback("localhost") && !is_loopback("0.0.0.0"));
    }
}
