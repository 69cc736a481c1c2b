//! The in-process delivery's tests: taps, latched history, depth, matching as DDS does.

use std::time::Duration;

use super::*;
use crate::{qos, Discovery, Node, NodeArgs, Shutdown};
use a2v_msgs::std_msgs;

fn node(name: &str) -> Node {
    node_on(120, name)
}

fn node_on(domain_id: u16, name: &str) -> Node {
    let discovery = Discovery::localhost(domain_id);
    Node::new(
        &crate::context(&discovery).unwrap(),
        name,
        &[],
        &NodeArgs::default(),
        Shutdown::new(),
    )
    .unwrap()
}

fn text(data: impl ToString) -> std_msgs::String {
    std_msgs::String {
        data: data.to_string(),
    }
}

/// The tap of a recorder that wants the writer `guid` alone.
async fn tap(guid: GUID) -> Tap {
    let mut feed = tap_writers(120, move |w| w.guid == guid);
    tokio::time::timeout(Duration::from_secs(1), feed.next())
        .await
        .expect("the writer is tapped")
        .1
}

fn read(sample: Sample) -> String {
    a2v_msgs::from_cdr::<std_msgs::String>(&sample.cdr)
        .unwrap()
        .data
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_tap_gets_what_is_published_after_it_in_order_and_counts_as_a_subscriber() {
    let mut node = node("volatile_talker");
    let publisher = node
        .publisher::<std_msgs::String>("/in_process/volatile", qos::reliable())
        .unwrap();
    let guid = publisher.guid();
    assert!(is_local(guid));
    assert_eq!(publisher.subscription_count(), 0);
    publisher
        .async_publish(text("before the tap"))
        .await
        .unwrap();

    let tap = tap(guid).await;
    assert_eq!(publisher.subscription_count(), 1);
    for i in 0..DEPTH + 3 {
        publisher.async_publish(text(i)).await.unwrap();
    }
    assert_eq!(tap.dropped(), 3, "a full tap drops the oldest");
    let got: Vec<String> = std::iter::from_fn(|| tap.try_recv()).map(read).collect();
    assert_eq!(
        got,
        (3..DEPTH + 3).map(|i| i.to_string()).collect::<Vec<_>>()
    );

    drop(tap);
    assert_eq!(
        publisher.subscription_count(),
        0,
        "a dropped tap no longer counts"
    );
    drop(publisher);
    assert!(
        !is_local(guid),
        "a dropped writer is no longer this process's"
    );
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_recorder_taps_the_writers_it_wants_as_they_are_created() {
    async fn next(feed: &mut TapFeed) -> Option<(WriterInfo, Tap)> {
        tokio::time::timeout(Duration::from_millis(300), feed.next())
            .await
            .ok()
    }
    let mut node = node("late_talker");
    let early = node
        .publisher::<std_msgs::String>("/in_process/early", qos::reliable())
        .unwrap();
    let mut feed = tap_writers(120, |w| {
        w.topic.starts_with("rt/in_process/early") || w.topic == "rt/in_process/late"
    });
    let (writer, early_tap) = next(&mut feed).await.expect("a live writer is tapped");
    assert_eq!(writer.guid, early.guid());
    node.publisher::<std_msgs::String>("/in_process/unwanted", qos::reliable())
        .unwrap();
    node_on(121, "late_elsewhere")
        .publisher::<std_msgs::String>("/in_process/late", qos::reliable())
        .unwrap();
    let late = node
        .publisher::<std_msgs::String>("/in_process/late", qos::reliable())
        .unwrap();
    late.async_publish(text("first")).await.unwrap();
    let (writer, late_tap) = next(&mut feed).await.expect("a new writer is tapped");
    assert_eq!(
        writer.guid,
        late.guid(),
        "not the unwanted one, nor another domain's"
    );
    assert_eq!(
        read(late_tap.try_recv().unwrap()),
        "first",
        "from its first message"
    );
    assert!(next(&mut feed).await.is_none());
    drop((early_tap, late_tap));
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_latched_writer_hands_a_new_tap_its_history_first() {
    let mut node = node("latched_talker");
    let depth_2 = qos::latched().history(History::KeepLast { depth: 2 });
    let publisher = node
        .publisher::<std_msgs::String>("/in_process/latched", depth_2)
        .unwrap();
    for word in ["a", "b", "c"] {
        publisher.async_publish(text(word)).await.unwrap();
    }
    let tap = tap(publisher.guid()).await;
    publisher.async_publish(text("d")).await.unwrap();
    let got: Vec<String> = std::iter::from_fn(|| tap.try_recv()).map(read).collect();
    assert_eq!(got, ["b", "c", "d"]);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_writer_reaches_only_the_subscriptions_dds_would_match_it_with() {
    let topic = "/in_process/scoped";
    let mut talker = node("scoped_talker");
    let best_effort = talker
        .publisher::<std_msgs::String>(topic, qos::sensor_data())
        .unwrap();
    let mut listener = node("scoped_listener");
    let lenient = listener
        .subscription::<std_msgs::String>(topic, qos::sensor_data())
        .unwrap();
    let strict = listener
        .subscription::<std_msgs::String>(topic, qos::reliable())
        .unwrap();
    let mut elsewhere = node_on(121, "scoped_elsewhere");
    let other_domain = elsewhere
        .subscription::<std_msgs::String>(topic, qos::sensor_data())
        .unwrap();
    assert_eq!(
        best_effort.subscription_count(),
        1,
        "only the best-effort subscription on its own domain"
    );
    for (subscription, hears) in [(&lenient, true), (&strict, false), (&other_domain, false)] {
        assert_eq!(
            best_effort
                .writer
                .state()
                .inboxes
                .iter()
                .any(|i| std::ptr::eq(i.as_ptr(), Arc::as_ptr(&subscription.reader.inbox))),
            hears
        );
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn subscriptions_here_get_each_message_once_and_dds_still_serves_the_others() {
    let topic = "/in_process/shared";
    let (mut early, mut talker, mut late, mut outside) =
        (node("early"), node("talker"), node("late"), node("outside"));
    let before = early
        .subscription::<std_msgs::String>(topic, qos::reliable())
        .unwrap();
    let publisher = talker
        .publisher::<std_msgs::String>(topic, qos::reliable())
        .unwrap();
    let after = late
        .subscription::<std_msgs::String>(topic, qos::reliable())
        .unwrap();
    assert_eq!(
        publisher.subscription_count(),
        2,
        "both subscriptions of this process, not their DDS readers"
    );
    // A plain DDS reader stands for a process elsewhere; with it the writer writes to DDS
    // too, so the subscriptions here hear every message twice and must drop one.
    let dds_topic = outside
        .topic(topic, "std_msgs/msg/String", &qos::reliable())
        .unwrap();
    let plain = outside
        .ros()
        .unwrap()
        .create_subscription::<std_msgs::String>(&dds_topic, Some(qos::reliable()))
        .unwrap();
    assert!(
        talker
            .wait_for_subscribers(&publisher, 3, Duration::from_secs(10))
            .await,
        "the DDS reader is discovered"
    );
    tokio::time::sleep(Duration::from_millis(300)).await;
    for i in 0..5 {
        publisher.async_publish(text(i)).await.unwrap();
    }
    let expected: Vec<String> = (0..5).map(|i| i.to_string()).collect();
    for subscription in [&before, &after] {
        let mut stream = std::pin::pin!(subscription.async_stream());
        let got: Vec<String> = tokio::time::timeout(
            Duration::from_secs(10),
            (&mut stream).take(5).map(|r| r.unwrap().0.data).collect(),
        )
        .await
        .unwrap();
        assert_eq!(got, expected);
        let extra = tokio::time::timeout(Duration::from_millis(500), stream.next()).await;
        assert!(extra.is_err(), "a message came twice: {extra:?}");
    }
    let over_dds: Vec<String> = tokio::time::timeout(
        Duration::from_secs(10),
        std::pin::pin!(plain.async_stream())
            .take(5)
            .map(|r| r.unwrap().0.data)
            .collect(),
    )
    .await
    .unwrap();
    assert_eq!(over_dds, expected);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn only_dds_readers_the_writer_matches_count_as_subscribers() {
    let topic = "/in_process/matched";
    let (mut talker, mut latched_node, mut plain_node) = (
        node("matched_talker"),
        node("matched_latched"),
        node("matched_plain"),
    );
    let publisher = talker
        .publisher::<std_msgs::String>(topic, qos::reliable())
        .unwrap();
    // Transient-local durability asked of a volatile writer: DDS does not match the two.
    let latched_topic = latched_node
        .topic(topic, "std_msgs/msg/String", &qos::latched())
        .unwrap();
    let latched = latched_node
        .ros()
        .unwrap()
        .create_subscription::<std_msgs::String>(&latched_topic, Some(qos::latched()))
        .unwrap();
    let World::Dds(participant) = &publisher.writer.world else {
        unreachable!("a DDS node's writer")
    };
    let discovered = |guid: GUID| {
        participant
            .discovered_readers()
            .iter()
            .any(|r| r.reader_proxy.remote_reader_guid == guid)
    };
    let deadline = tokio::time::Instant::now() + Duration::from_secs(10);
    while !discovered(latched.guid()) {
        assert!(
            tokio::time::Instant::now() < deadline,
            "the transient-local reader was never discovered"
        );
        tokio::time::sleep(Duration::from_millis(20)).await;
    }
    assert_eq!(
        publisher.subscription_count(),
        0,
        "a reader the writer does not match counted"
    );
    let plain_topic = plain_node
        .topic(topic, "std_msgs/msg/String", &qos::reliable())
        .unwrap();
    let _plain = plain_node
        .ros()
        .unwrap()
        .create_subscription::<std_msgs::String>(&plain_topic, Some(qos::reliable()))
        .unwrap();
    assert!(
        talker
            .wait_for_subscribers(&publisher, 1, Duration::from_secs(10))
            .await,
        "the volatile reader is matched"
    );
    assert_eq!(publisher.subscription_count(), 1);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_subscription_keeps_the_newest_of_its_depth_and_counts_the_rest() {
    let topic = "/in_process/keep_last";
    let (mut talker, mut listener) = (node("keep_last_talker"), node("keep_last_listener"));
    let publisher = talker
        .publisher::<std_msgs::String>(topic, qos::reliable())
        .unwrap();
    let subscription = listener
        .subscription::<std_msgs::String>(
            topic,
            qos::reliable().history(History::KeepLast { depth: 2 }),
        )
        .unwrap();
    // As DDS, nothing for a subscription of another type on the topic.
    let _other_type = listener
        .subscription::<std_msgs::Header>(topic, qos::reliable())
        .unwrap();
    assert_eq!(publisher.subscription_count(), 1);
    for i in 0..5 {
        publisher.async_publish(text(i)).await.unwrap();
    }
    assert_eq!(subscription.dropped(), 3);
    let got: Vec<String> = std::pin::pin!(subscription.async_stream())
        .take(2)
        .map(|r| r.unwrap().0.data)
        .collect()
        .await;
    assert_eq!(got, ["3", "4"]);
}
