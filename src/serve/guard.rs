//! What every request must show before it is served: a `Host` naming this server (a page
//! of another site reaching it through a name it controls is refused), an `Origin`, when
//! given, of this server (a page of another site posting to it is refused), and, for a
//! `POST`, a JSON body (`Content-Type: application/json`, which a page of another site
//! cannot send without the browser asking the server first).

use std::net::{IpAddr, SocketAddr};
use std::sync::Arc;

use axum::extract::{Request, State};
use axum::http::{header, Method, StatusCode};
use axum::middleware::Next;
use axum::response::Response;

use super::{error, Server};

/// Longest header value echoed in a refusal.
const ECHOED: usize = 80;

/// The addresses a request may name: `localhost`, a loopback address or the bound address,
/// with the bound port (any IP address when bound to all interfaces).
#[derive(Clone, Debug)]
pub(super) struct Addresses {
    bound: SocketAddr,
}

impl Addresses {
    pub(super) fn new(bound: SocketAddr) -> Addresses {
        Addresses { bound }
    }

    /// Whether `host` (a `Host` header: `name[:port]`) is this server.
    fn is_host(&self, host: &str) -> bool {
        // `name`, `[ipv6]`, either with `:port`.
        let (name, port) = match host.strip_prefix('[') {
            Some(rest) => match rest.split_once(']') {
                Some((name, "")) => (name, None),
                Some((name, port)) => match port.strip_prefix(':') {
                    Some(port) => (name, Some(port)),
                    None => return false,
                },
                None => return false,
            },
            None => match host.rsplit_once(':') {
                Some((name, port)) => (name, Some(port)),
                None => (host, None),
            },
        };
        let port = match port {
            None => 80,
            Some(p) if !p.is_empty() && p.bytes().all(|b| b.is_ascii_digit()) => {
                match p.parse::<u16>() {
                    Ok(p) => p,
                    Err(_) => return false,
                }
            }
            Some(_) => return false,
        };
        if port != self.bound.port() {
            return false;
        }
        if name.eq_ignore_ascii_case("localhost") {
            return true;
        }
        match name.parse::<IpAddr>() {
            Ok(ip) => ip.is_loopback() || ip == self.bound.ip() || self.bound.ip().is_unspecified(),
            Err(_) => false,
        }
    }

    /// Whether `origin` (an `Origin` header: `http://host[:port]`) is this server.
    fn is_origin(&self, origin: &str) -> bool {
        origin
            .strip_prefix("http://")
            .is_some_and(|host| !host.contains('/') && self.is_host(host))
    }
}

/// `text` cut to [`ECHOED`] characters for a message.
fn echoed(text: &str) -> String {
    match text.char_indices().nth(ECHOED) {
        Some((i, _)) => format!("{}...", &text[..i]),
        None => text.to_string(),
    }
}

/// Refuses, before any route, a request naming another host (403), one from another
/// site's page (403) and a `POST` whose body is not declared JSON (415).
pub(super) async fn same_site_json(
    State(server): State<Arc<Server>>,
    request: Request,
    next: Next,
) -> Response {
    let addresses = &server.addresses;
    let bound = addresses.bound;
    let headers = request.headers();
    let text = |name| headers.get(name).map(|v| v.to_str().unwrap_or("\u{fffd}"));
    match text(header::HOST) {
        None => {
            return error(
                StatusCode::FORBIDDEN,
                format!("the request has no Host header; this server is http://{bound}/"),
            )
        }
        Some(host) if !addresses.is_host(host) => {
            return error(
                StatusCode::FORBIDDEN,
                format!(
                    "the request's Host `{}` is not this server; it answers as http://{bound}/",
                    echoed(host)
                ),
            )
        }
        Some(_) => {}
    }
    if let Some(origin) = text(header::ORIGIN) {
        if !addresses.is_origin(origin) {
            return error(
                StatusCode::FORBIDDEN,
                format!(
                    "cross-site request refused: Origin `{}` is not this server \
                     (http://{bound})",
                    echoed(origin)
                ),
            );
        }
    }
    if request.method() == Method::POST {
        let json = text(header::CONTENT_TYPE).is_some_and(|t| {
            let media = t.split(';').next().unwrap_or("").trim();
            media.eq_ignore_ascii_case("application/json")
        });
        if !json {
            return error(
                StatusCode::UNSUPPORTED_MEDIA_TYPE,
                format!(
                    "a request body must be JSON sent with Content-Type: application/json, \
                     got {}",
                    text(header::CONTENT_TYPE).map_or("no Content-Type".to_string(), |t| format!(
                        "`{}`",
                        echoed(t)
                    ))
                ),
            );
        }
    }
    next.run(request).await
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hosts_name_this_server() {
        let local = Addresses::new("127.0.0.1:7878".parse().unwrap());
        for host in [
            "127.0.0.1:7878",
            "localhost:7878",
            "LOCALHOST:7878",
            "[::1]:7878",
        ] {
            assert!(local.is_host(host), "{host}");
        }
        for host in [
            "evil.example:7878",
            "127.0.0.1:7879",
            "127.0.0.1",
            "192.168.1.2:7878",
            "[::1",
            "127.0.0.1:+7878",
            "",
        ] {
            assert!(!local.is_host(host), "{host}");
        }
        assert!(local.is_origin("http://localhost:7878"));
        assert!(!local.is_origin("http://evil.example"));
        assert!(!local.is_origin("null"));
        assert!(!local.is_origin("https://localhost:7878"));
        assert!(!local.is_origin("http://localhost:7878/x"));
        let all = Addresses::new("0.0.0.0:80".parse().unwrap());
        assert!(all.is_host("192.168.1.2"));
        assert!(all.is_host("localhost"));
        assert!(!all.is_host("rebound.example"));
        assert_eq!(echoed(&"x".repeat(200)).len(), ECHOED + 3);
    }
}
