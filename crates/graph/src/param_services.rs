//! A node's six parameter services, as rclcpp serves them, describing each parameter with its
//! description, type, range and choices for `ros2 param describe`. ros2-client's own services
//! describe every parameter as "(description missing, not implemented)" and report a set as
//! done that the node never sees, so they are turned off and these serve instead. A node reads
//! its parameters once, when it is configured: they are read only here, and a set is refused
//! with the reason, as rclcpp refuses a read-only parameter.

use std::sync::Arc;

use anyhow::{Context as _, Result};
use futures::future::{join_all, BoxFuture, FutureExt as _};
use ros2_client::parameters::raw;
use ros2_client::qos::History;
use ros2_client::rcl_interfaces::*;
use ros2_client::{Message, Name, QosProfile, Server, ServiceMapping, ServiceTypeName};

use crate::params::{ParamSpec, ParameterValue, Params, Range};

/// What the services answer from: the declarations and the values the node started with.
struct Table {
    specs: Vec<ParamSpec>,
    params: Params,
}

impl Table {
    fn value(&self, name: &str) -> raw::ParameterValue {
        self.params
            .get(name)
            .cloned()
            .unwrap_or(ParameterValue::NotSet)
            .into()
    }

    fn list(&self, request: ListParametersRequest) -> ListParametersResponse {
        // No name holds a '.', so every one is at depth 1 and a prefix can only be whole.
        let names = self
            .specs
            .iter()
            .map(|s| s.name.to_owned())
            .filter(|n| request.prefixes.is_empty() || request.prefixes.contains(n))
            .collect();
        ListParametersResponse {
            result: ListParametersResult {
                names,
                prefixes: vec![],
            },
        }
    }

    fn describe(&self, name: &str) -> raw::ParameterDescriptor {
        let Some(spec) = self.specs.iter().find(|s| s.name == name) else {
            return raw::ParameterDescriptor {
                name: name.to_owned(),
                r#type: raw::ParameterType::NOT_SET,
                description: "not a parameter of this node".to_owned(),
                additional_constraints: String::new(),
                read_only: true,
                dynamic_typing: false,
                floating_point_range: vec![],
                integer_range: vec![],
            };
        };
        let (integer_range, floating_point_range) = match spec.range {
            Some(Range::Integer(from_value, to_value)) => (
                vec![raw::IntegerRange {
                    from_value,
                    to_value,
                    step: 0,
                }],
                vec![],
            ),
            Some(Range::Double(from_value, to_value)) => (
                vec![],
                vec![raw::FloatingPointRange {
                    from_value,
                    to_value,
                    step: 0.0,
                }],
            ),
            None => (vec![], vec![]),
        };
        let additional_constraints = match (spec.range, spec.constraints()) {
            (None, choices) if !choices.is_empty() => format!("one of: {choices}"),
            _ => String::new(),
        };
        raw::ParameterDescriptor {
            name: name.to_owned(),
            r#type: self.value(name).ptype,
            description: spec.description().to_owned(),
            additional_constraints,
            read_only: true,
            dynamic_typing: false,
            floating_point_range,
            integer_range,
        }
    }

    fn refuse(&self, parameter: &raw::Parameter) -> raw::SetParametersResult {
        let name = &parameter.name;
        let reason = if self.specs.iter().any(|s| s.name == name.as_str()) {
            format!("parameter '{name}' is read only: the node reads its parameters once, when it is configured; set it at start-up (--ros-args -p {name}:=VALUE, or in a params file)")
        } else {
            format!("parameter '{name}' is not declared by this node")
        };
        raw::SetParametersResult {
            successful: false,
            reason,
        }
    }
}

/// Where a node's services are served.
pub(crate) enum Host<'a> {
    Dds(&'a mut ros2_client::Node),
    Zenoh(&'a a2v_zenoh::Node),
}

/// Serves the parameter services of the node `fqn` until the returned task is aborted.
pub(crate) fn serve(
    mut host: Host,
    fqn: &str,
    specs: Vec<ParamSpec>,
    params: Params,
) -> Result<tokio::task::JoinHandle<()>> {
    let table = Arc::new(Table { specs, params });
    let [t1, t2, t3, t4, t5, t6] = [(); 6].map(|()| table.clone());
    let services = vec![
        host.answer(fqn, "list_parameters", "ListParameters", move |r| {
            t1.list(r)
        })?,
        host.answer(
            fqn,
            "get_parameters",
            "GetParameters",
            move |r: GetParametersRequest| GetParametersResponse {
                values: r.names.iter().map(|n| t2.value(n)).collect(),
            },
        )?,
        host.answer(
            fqn,
            "get_parameter_types",
            "GetParameterTypes",
            move |r: GetParameterTypesRequest| GetParameterTypesResponse {
                values: r.names.iter().map(|n| t3.value(n).ptype).collect(),
            },
        )?,
        host.answer(
            fqn,
            "describe_parameters",
            "DescribeParameters",
            move |r: DescribeParametersRequest| DescribeParametersResponse {
                values: r.names.iter().map(|n| t4.describe(n)).collect(),
            },
        )?,
        host.answer(
            fqn,
            "set_parameters",
            "SetParameters",
            move |r: SetParametersRequest| SetParametersResponse {
                results: r.parameter.iter().map(|p| t5.refuse(p)).collect(),
            },
        )?,
        host.answer(
            fqn,
            "set_parameters_atomically",
            "SetParametersAtomically",
            move |r: SetParametersRequest| {
                let refused = r.parameter.first().map(|p| t6.refuse(p));
                SetParametersAtomicallyResponse {
                    result: refused.unwrap_or(raw::SetParametersResult {
                        successful: true,
                        reason: String::new(),
                    }),
                }
            },
        )?,
    ];
    Ok(tokio::spawn(async move {
        join_all(services).await;
    }))
}

impl Host<'_> {
    /// Serves `<fqn>/<service>`, of type `rcl_interfaces/srv/<type_name>`: the future answers
    /// each call with `respond`'s response, for as long as it runs.
    fn answer<Req, Resp>(
        &mut self,
        fqn: &str,
        service: &str,
        type_name: &str,
        respond: impl Fn(Req) -> Resp + Send + 'static,
    ) -> Result<BoxFuture<'static, ()>>
    where
        Req: Message + Clone + Send + Sync + 'static,
        Resp: Message + Send + Sync + 'static,
    {
        let name = format!("{fqn}/{service}");
        Ok(match self {
            Host::Dds(node) => answer_dds(dds_server(node, &name, type_name)?, respond).boxed(),
            Host::Zenoh(node) => {
                answer_zenoh(zenoh_server(node, &name, type_name)?, respond).boxed()
            }
        })
    }
}

fn dds_server<Req, Resp>(
    node: &mut ros2_client::Node,
    name: &str,
    type_name: &str,
) -> Result<Server<Req, Resp>>
where
    Req: Message + Clone + 'static,
    Resp: Message + 'static,
{
    let qos = QosProfile::publisher_default().history(History::KeepLast { depth: 10 });
    let ros_name = Name::parse(name).map_err(|e| anyhow::anyhow!("service name {name}: {e:?}"))?;
    node.create_server(
        ServiceMapping::Enhanced,
        &ros_name,
        &ServiceTypeName::new("rcl_interfaces", type_name),
        qos.clone(),
        qos,
    )
    .map_err(|e| anyhow::anyhow!("cannot serve {name}: {e:?}"))
}

/// Answers each request to `server` with `respond`'s response, for as long as it runs.
async fn answer_dds<Req, Resp>(server: Server<Req, Resp>, respond: impl Fn(Req) -> Resp)
where
    Req: Message + Clone + 'static,
    Resp: Message + 'static,
{
    loop {
        match server.async_receive_request().await {
            Ok((id, request)) => {
                if let Err(e) = server.async_send_response(id, respond(request)).await {
                    log::warn!("a parameter service could not respond: {e:?}");
                }
            }
            Err(e) => log::warn!("a parameter service dropped an unreadable request: {e:?}"),
        }
    }
}

/// A parameter service as rclcpp's over rmw_zenoh: its QoS is rmw's parameters profile
/// (reliable, volatile, the newest 1000).
fn zenoh_server(node: &a2v_zenoh::Node, name: &str, type_name: &str) -> Result<a2v_zenoh::Server> {
    let ros_type = format!("rcl_interfaces/srv/{type_name}");
    let type_hash =
        a2v_msgs::type_hash(&ros_type).with_context(|| format!("no type hash for {ros_type}"))?;
    node.server(a2v_zenoh::TopicInfo {
        name: name.to_owned(),
        dds_type: format!("rcl_interfaces::srv::dds_::{type_name}_"),
        type_hash,
        qos: a2v_zenoh::Qos {
            reliable: true,
            transient_local: false,
            keep_all: false,
            depth: 1000,
        },
    })
}

async fn answer_zenoh<Req, Resp>(server: a2v_zenoh::Server, respond: impl Fn(Req) -> Resp)
where
    Req: Message,
    Resp: Message,
{
    let name = server.service().name.clone();
    while let Some(call) = server.recv().await {
        let answered = match call {
            Ok(call) => match a2v_msgs::from_cdr::<Req>(&call.cdr) {
                Ok(request) => call.reply(a2v_msgs::to_cdr(&respond(request))).await,
                Err(e) => Err(anyhow::anyhow!("an unreadable request: {e}")),
            },
            Err(e) => Err(e),
        };
        if let Err(e) = answered {
            log::warn!("{name} dropped a call: {e:#}");
        }
    }
}

#[cfg(test)]
mod tests {
    use std::time::Duration;

    use ros2_client::{Client, NodeName, NodeOptions};

    use super::*;
    use crate::config::Config as _;
    use crate::{Discovery, Node, NodeArgs, ParameterValue as P, Shutdown};

    crate::node_config! {
        // Only its declarations are served here; the config tests read it.
        #[allow(dead_code)]
        struct Example {
            /// Frames per
            /// second.
            rate: f64 = 20.0, range(0.5, 100.0),
            /// Video format.
            video: String = "auto", choices("mp4", "gif", "auto"),
        }
    }

    fn context() -> crate::Context {
        crate::context(&Discovery::localhost(122)).unwrap()
    }

    /// Calls the service `name` of /described as another ROS 2 node does, with ros2-client's
    /// own service client.
    async fn call<Req, Resp>(
        asker: &mut ros2_client::Node,
        name: &str,
        type_name: &str,
        request: Req,
    ) -> Resp
    where
        Req: Message + Clone + 'static,
        Resp: Message + 'static,
    {
        let qos = QosProfile::publisher_default();
        let client: Client<Req, Resp> = asker
            .create_client(
                ServiceMapping::Enhanced,
                &Name::new("/described", name).unwrap(),
                &ServiceTypeName::new("rcl_interfaces", type_name),
                qos.clone(),
                qos,
            )
            .unwrap();
        // ros2-client tells a waiting client of a match through a channel of 8 that drops what
        // does not fit, so under load the one event it waits for can be lost and the wait never
        // ends; each new wait looks at the matches made so far first.
        let mut discovered = false;
        for _ in 0..10 {
            let wait = client.wait_for_service(asker);
            if tokio::time::timeout(Duration::from_secs(2), wait)
                .await
                .is_ok()
            {
                discovered = true;
                break;
            }
        }
        assert!(discovered, "the service is not discovered in 20 s");
        // wait_for_service sees the match from our side only; a reply the server sends before
        // its own writer has matched our reader is lost (both volatile), as CI once met under
        // load: ask again, as a ROS 2 client whose call times out does.
        for _ in 0..4 {
            let call = client.async_call_service(request.clone());
            if let Ok(reply) = tokio::time::timeout(Duration::from_secs(5), call).await {
                return reply.unwrap();
            }
        }
        panic!("the service did not answer four calls of 5 s");
    }

    #[tokio::test(flavor = "multi_thread", worker_threads = 2)]
    async fn a_peer_is_told_each_parameter_with_its_description_and_range_and_no_set_takes() {
        let args = NodeArgs {
            params: vec![("rate".into(), P::Double(30.0))],
            ..NodeArgs::default()
        };
        let _node = Node::new(
            &context(),
            "described",
            &Example::declare(),
            &args,
            Shutdown::new(),
        )
        .unwrap();
        let mut asker = context()
            .dds()
            .unwrap()
            .new_node(NodeName::new("/", "asker").unwrap(), NodeOptions::new())
            .unwrap();
        let spinner = asker.spinner().unwrap();
        tokio::spawn(spinner.spin());

        let listed: ListParametersResponse = call(
            &mut asker,
            "list_parameters",
            "ListParameters",
            ListParametersRequest {
                prefixes: vec![],
                depth: 0,
            },
        )
        .await;
        assert_eq!(listed.result.names, ["rate", "video"]);
        let got: GetParametersResponse = call(
            &mut asker,
            "get_parameters",
            "GetParameters",
            GetParametersRequest {
                names: vec!["rate".into(), "speed".into()],
            },
        )
        .await;
        assert_eq!(
            got.values[0].double_value, 30.0,
            "the value it started with"
        );
        assert_eq!(got.values[1].ptype, raw::ParameterType::NOT_SET);
        let described: DescribeParametersResponse = call(
            &mut asker,
            "describe_parameters",
            "DescribeParameters",
            DescribeParametersRequest {
                names: vec!["rate".into(), "video".into()],
            },
        )
        .await;
        let (rate, video) = (&described.values[0], &described.values[1]);
        assert_eq!(rate.description, "Frames per second.");
        assert_eq!(rate.r#type, raw::ParameterType::DOUBLE);
        assert_eq!(
            (
                rate.floating_point_range[0].from_value,
                rate.floating_point_range[0].to_value
            ),
            (0.5, 100.0)
        );
        assert!(rate.read_only);
        assert_eq!(video.additional_constraints, "one of: mp4, gif or auto");
        let set: SetParametersResponse = call(
            &mut asker,
            "set_parameters",
            "SetParameters",
            SetParametersRequest {
                parameter: vec![raw::Parameter {
                    name: "rate".into(),
                    value: P::Double(10.0).into(),
                }],
            },
        )
        .await;
        assert!(!set.results[0].successful);
        assert!(
            set.results[0].reason.contains("read only"),
            "{}",
            set.results[0].reason
        );
    }
}
