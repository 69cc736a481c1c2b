//! Service servers as rmw_zenoh serves them: a complete queryable on the service's key
//! (`<domain>/<service>/<DDS type>/<type hash>`, the type without `Request_`/`Response_`); each
//! query is one request, its payload the request's CDR and its attachment the client's
//! sequence number, time stamp and GID; the reply carries the response's CDR and an attachment
//! with the same sequence number and GID, by which the client pairs it with its call.

use anyhow::{Context as _, Result};
use zenoh::handlers::FifoChannelHandler;
use zenoh::key_expr::KeyExpr;
use zenoh::liveliness::LivelinessToken;
use zenoh::query::{Query, Queryable};
use zenoh::Wait as _;

use crate::{z, Attachment, EntityKind, Node, TopicInfo};

pub struct Server {
    queryable: Queryable<FifoChannelHandler<Query>>,
    topic: TopicInfo,
    _token: LivelinessToken,
}

/// One call: the request's CDR (encapsulation header included) and who made it.
pub struct Request {
    pub cdr: Vec<u8>,
    pub attachment: Attachment,
    query: Query,
    /// The server's key, which the reply is on (the query's may be a wildcard).
    key: KeyExpr<'static>,
}

impl Node {
    /// A service server; `service.name` is the service's name, `dds_type` its type as
    /// `pkg::srv::dds_::Type_`, `type_hash` the service type's hash.
    pub fn server(&self, service: TopicInfo) -> Result<Server> {
        let (token_key, _) = self.endpoint(EntityKind::ServiceServer, &service);
        let key = self.data_key(&service);
        let declared = self
            .session
            .inner
            .session
            .declare_queryable(key.clone())
            .complete(true)
            .wait();
        let queryable = z(declared, || format!("cannot serve {key}"))?;
        let token = self.session.token(token_key)?;
        Ok(Server {
            queryable,
            topic: service,
            _token: token,
        })
    }
}

impl Server {
    pub fn service(&self) -> &TopicInfo {
        &self.topic
    }

    /// The next call (None once the server is closed); an error names what was wrong with one
    /// that was not an rmw_zenoh client's (no payload or no attachment), and the next call
    /// goes on.
    pub async fn recv(&self) -> Option<Result<Request>> {
        let query = self.queryable.recv_async().await.ok()?;
        Some(request(query, self.queryable.key_expr().clone()))
    }
}

fn request(query: Query, key: KeyExpr<'static>) -> Result<Request> {
    let attachment = query
        .attachment()
        .with_context(|| format!("a call of {key} has no attachment"))?;
    let attachment =
        Attachment::from_bytes(attachment).with_context(|| format!("a call of {key}"))?;
    let cdr = query
        .payload()
        .with_context(|| format!("a call of {key} has no request"))?
        .to_bytes()
        .into_owned();
    Ok(Request {
        cdr,
        attachment,
        query,
        key,
    })
}

impl Request {
    /// Answers the call with the response's CDR (encapsulation header included).
    pub async fn reply(self, cdr: Vec<u8>) -> Result<()> {
        let attachment = Attachment {
            source_time: crate::now_ns(),
            ..self.attachment
        };
        let replied = self
            .query
            .reply(self.key.clone(), cdr)
            .attachment(attachment.to_bytes())
            .await;
        z(replied, || format!("cannot answer a call of {}", self.key))
    }
}
