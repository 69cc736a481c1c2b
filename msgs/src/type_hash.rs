//! RIHS01 type hashes (REP 2011), as ROS 2 Jazzy's rosidl computes them and rosbag2 stores them
//! (an MCAP channel's `topic_type_hash`, metadata.yaml's `type_description_hash`): SHA-256 of
//! the JSON type description of the type and of every type it refers to (each field's name,
//! type id, capacities and nested type; constants, defaults and comments left out).

use std::collections::BTreeMap;

use sha2::{Digest, Sha256};

use crate::msg_syntax::{canonical_name, msg_text, srv_text};

/// `RIHS01_` and 64 hex digits; None if the type, or one it refers to, is unknown or does not
/// parse.
pub fn type_hash(type_name: &str) -> Option<String> {
    let root = canonical_name(type_name)?;
    let mut described = BTreeMap::new();
    describe(&root, &mut described)?;
    let root_description = described.remove(&root)?;
    // Python's json.dumps layout, which rosidl hashes: ", " and ": " between items; referenced
    // types sorted by name.
    let referenced: Vec<String> = described.into_values().collect();
    let json = format!(
        "{{\"type_description\": {root_description}, \"referenced_type_descriptions\": [{}]}}",
        referenced.join(", ")
    );
    let digest = Sha256::digest(json.as_bytes());
    Some(format!(
        "RIHS01_{}",
        digest
            .iter()
            .map(|b| format!("{b:02x}"))
            .collect::<String>()
    ))
}

/// Adds the JSON descriptions of `type_name` and of the types it refers to.
fn describe(type_name: &str, described: &mut BTreeMap<String, String>) -> Option<()> {
    if described.contains_key(type_name) {
        return Some(());
    }
    // (Held while its fields are described, against a type that refers back to itself.)
    described.insert(type_name.to_owned(), String::new());
    let mut fields = fields_of(type_name)?;
    for field in &fields {
        if !field.nested.is_empty() {
            describe(&field.nested, described)?;
        }
    }
    // rosidl gives a message without fields one placeholder member.
    if fields.is_empty() {
        fields.push(Field {
            name: "structure_needs_at_least_one_member".into(),
            type_id: UINT8,
            capacity: 0,
            string_capacity: 0,
            nested: String::new(),
        });
    }
    let fields: Vec<String> = fields.iter().map(Field::json).collect();
    described.insert(
        type_name.to_owned(),
        format!(
            "{{\"type_name\": \"{type_name}\", \"fields\": [{}]}}",
            fields.join(", ")
        ),
    );
    Some(())
}

/// The fields of a message, of a service request or response (from the .msg or .srv text),
/// or of the two types rosidl derives for every service (rosidl_parser's `Service`): the
/// service itself, whose fields are its three messages, and its `_Event`, which
/// `ros2 service echo` shows.
fn fields_of(type_name: &str) -> Option<Vec<Field>> {
    let nested = |name: &str, type_id, capacity, nested: String| Field {
        name: name.into(),
        type_id,
        capacity,
        string_capacity: 0,
        nested,
    };
    if srv_text(type_name).is_some() {
        return Some(vec![
            nested("request_message", NESTED, 0, format!("{type_name}_Request")),
            nested(
                "response_message",
                NESTED,
                0,
                format!("{type_name}_Response"),
            ),
            nested("event_message", NESTED, 0, format!("{type_name}_Event")),
        ]);
    }
    if let Some(service) = type_name
        .strip_suffix("_Event")
        .filter(|service| srv_text(service).is_some())
    {
        let info = "service_msgs/msg/ServiceEventInfo".to_owned();
        let one = BOUNDED_SEQUENCE + NESTED;
        return Some(vec![
            nested("info", NESTED, 0, info),
            nested("request", one, 1, format!("{service}_Request")),
            nested("response", one, 1, format!("{service}_Response")),
        ]);
    }
    let package = type_name.split('/').next()?;
    let mut fields = Vec::new();
    for line in msg_text(type_name)?.lines() {
        fields.extend(parse_field(line, package)?);
    }
    Some(fields)
}

const NESTED: u32 = 1;
const UINT8: u32 = 3;
const BOUNDED_STRING: u32 = 21;
const BOUNDED_WSTRING: u32 = 22;
/// Added to the element's id for a fixed array, a bounded and an unbounded sequence.
const ARRAY: u32 = 48;
const BOUNDED_SEQUENCE: u32 = 96;
const SEQUENCE: u32 = 144;

/// type_description_interfaces/FieldType's ids of the .msg primitives. A .msg `char` is IDL
/// `uint8` (rosidl_adapter), so it hashes as one; `byte` is `octet`, FIELD_TYPE_BYTE.
fn primitive_id(name: &str) -> Option<u32> {
    Some(match name {
        "int8" => 2,
        "uint8" | "char" => UINT8,
        "int16" => 4,
        "uint16" => 5,
        "int32" => 6,
        "uint32" => 7,
        "int64" => 8,
        "uint64" => 9,
        "float32" => 10,
        "float64" => 11,
        "bool" => 15,
        "byte" => 16,
        "string" => 17,
        "wstring" => 18,
        _ => return None,
    })
}

struct Field {
    name: String,
    type_id: u32,
    capacity: u64,
    string_capacity: u64,
    /// `pkg/msg/Type`, or empty for a primitive.
    nested: String,
}

impl Field {
    fn json(&self) -> String {
        format!(
            "{{\"name\": \"{}\", \"type\": {{\"type_id\": {}, \"capacity\": {}, \"string_capacity\": {}, \"nested_type_name\": \"{}\"}}}}",
            self.name, self.type_id, self.capacity, self.string_capacity, self.nested
        )
    }
}

/// A field of a .msg line: Some(None) for a comment, blank line or constant; None if it does
/// not parse.
fn parse_field(line: &str, package: &str) -> Option<Option<Field>> {
    let line = without_comment(line).trim();
    let Some((type_token, rest)) = line.split_once(char::is_whitespace) else {
        return if line.is_empty() { Some(None) } else { None };
    };
    let rest = rest.trim_start();
    let name_end = rest
        .find(|c: char| c.is_whitespace() || c == '=')
        .unwrap_or(rest.len());
    let (name, after) = rest.split_at(name_end);
    if name.is_empty() {
        return None;
    }
    if after.trim_start().starts_with('=') {
        return Some(None);
    }
    let (base, (offset, capacity)) = match type_token.split_once('[') {
        Some((base, bound)) => {
            let bound = bound.strip_suffix(']')?;
            let bounds = if bound.is_empty() {
                (SEQUENCE, 0)
            } else if let Some(n) = bound.strip_prefix("<=") {
                (BOUNDED_SEQUENCE, n.parse().ok()?)
            } else {
                (ARRAY, bound.parse().ok()?)
            };
            (base, bounds)
        }
        None => (type_token, (0, 0)),
    };
    let (id, string_capacity, nested) = if let Some(n) = base.strip_prefix("string<=") {
        (BOUNDED_STRING, n.parse().ok()?, String::new())
    } else if let Some(n) = base.strip_prefix("wstring<=") {
        (BOUNDED_WSTRING, n.parse().ok()?, String::new())
    } else if let Some(id) = primitive_id(base) {
        (id, 0, String::new())
    } else {
        let nested = if base.contains('/') {
            canonical_name(base)?
        } else {
            format!("{package}/msg/{base}")
        };
        (NESTED, 0, nested)
    };
    Some(Some(Field {
        name: name.to_owned(),
        type_id: offset + id,
        capacity,
        string_capacity,
        nested,
    }))
}

/// The line up to a `#` that is not inside a quoted default.
fn without_comment(line: &str) -> &str {
    let mut quote = None;
    for (i, c) in line.char_indices() {
        match (c, quote) {
            ('#', None) => return &line[..i],
            ('"' | '\'', None) => quote = Some(c),
            (c, Some(q)) if c == q => quote = None,
            _ => {}
        }
    }
    line
}

#[cfg(test)]
mod tests {
    #[test]
    fn every_msg_primitive_has_a_field_type_id() {
        for name in crate::msg_syntax::PRIMITIVES {
            assert!(primitive_id(name).is_some(), "{name}");
        }
        assert_eq!(primitive_id("Header"), None);
    }

    use super::*;

    /// std_msgs/msg/String's hash as ROS 2 Jazzy publishes it.
    #[test]
    fn string_hashes_as_in_jazzy() {
        assert_eq!(
            type_hash("std_msgs/msg/String").unwrap(),
            "RIHS01_df668c740482bbd48fb39d76a70dfd4bd59db1288021743503259e948f6b1a18"
        );
        assert_eq!(
            type_hash("std_msgs/String"),
            type_hash("std_msgs/msg/String")
        );
        assert_eq!(type_hash("std_msgs/msg/Nothing"), None);
    }

    /// A service's hash covers its request, response and derived event. The value is the one a
    /// ROS 2 Jazzy node (rmw_zenoh_cpp 0.2.13) put into its `get_parameters` service's
    /// liveliness token.
    #[test]
    fn get_parameters_hashes_as_in_jazzy() {
        assert_eq!(
            type_hash("rcl_interfaces/srv/GetParameters").unwrap(),
            "RIHS01_bf9803d5c74cf989a5de3e0c2e99444599a627c7ff75f97b8c05b01003675cbc"
        );
        for service in crate::msg_syntax::known_services() {
            assert!(type_hash(service).is_some(), "{service}");
        }
        assert_eq!(type_hash("rcl_interfaces/srv/Nothing"), None);
    }

    #[test]
    fn lines_parse_into_fields_constants_and_comments() {
        let field = |line: &str| {
            parse_field(line, "pkg")
                .expect("parses")
                .map(|f| (f.name, f.type_id, f.capacity, f.string_capacity, f.nested))
        };
        assert_eq!(
            field("float64[9]  k # 3x3 row-major matrix"),
            Some(("k".into(), 48 + 11, 9, 0, String::new()))
        );
        assert_eq!(
            field("std_msgs/Header header"),
            Some(("header".into(), NESTED, 0, 0, "std_msgs/msg/Header".into()))
        );
        assert_eq!(
            field("Point[<=4] corners"),
            Some(("corners".into(), 96 + NESTED, 4, 0, "pkg/msg/Point".into()))
        );
        assert_eq!(
            field("string<=8[] names"),
            Some(("names".into(), 144 + BOUNDED_STRING, 0, 8, String::new()))
        );
        assert_eq!(
            field("string label \"a # b\""),
            Some(("label".into(), 17, 0, 0, String::new()))
        );
        assert_eq!(field("uint8 DEBUG=10"), None);
        assert_eq!(field("int32 X = -1"), None);
        assert_eq!(field("  # a comment"), None);
        assert!(parse_field("float64[x] k", "pkg").is_none());
    }
}
