// A native eProsima Fast DDS peer for the interop tests and benchmarks, on ROS_DOMAIN_ID, with
// the participant settings rmw_fastrtps (Jazzy) uses for ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST
// (shared memory and UDPv4 transports, no multicast, 127.0.0.1 as initial peer), its UDP
// transport held to the loopback interface as everything on this machine must be;
// FASTDDS_BUILTIN_TRANSPORTS=UDPv4 leaves shared memory out.
//
// It carries each message as the CDR payload on the wire (encapsulation header included), so one
// program speaks every ROS 2 type: the type name is given, the bytes are the peer's.
//
//   fastdds_peer sub TOPIC=TYPE[@QOS][=COUNT]... [--count N] [--timeout S]
//       prints "ready" once its readers exist, then a line per sample:
//       TOPIC RECEIVED_UNIX_NS HEX_PAYLOAD
//       and exits 0 once every topic has its COUNT (N) samples, 3 if the timeout comes first.
//       With --stamps, a line is TOPIC RECEIVED_UNIX_NS STAMP_UNIX_NS BYTES instead, the stamp
//       read from the std_msgs/Header that begins the message (for benchmarks).
//   fastdds_peer pub [--timeout S]
//       reads lines "TOPIC TYPE QOS HEX_PAYLOAD" on stdin, waits until each topic has a matched
//       reader, writes them in order and waits for every reliable sample's acknowledgement.
//   fastdds_peer images --streams N --size S --rate HZ --count C [--timeout S]
//       the benchmark publisher: N reliable streams /bench/image_K of S×S rgb8
//       sensor_msgs/Image, C each at HZ, all streams at once, each stamped with its send time.
//
// QOS is reliable (keep last 10, volatile: rclcpp's default), sensor_data (best effort, keep
// last 5) or latched (reliable, transient local, keep last 1).
//
// With ROS_SECURITY_ENABLE=true it turns on DDS Security as rmw_fastrtps does, with the keys of
// $ROS_SECURITY_KEYSTORE/enclaves$ROS_SECURITY_ENCLAVE_OVERRIDE (Fast DDS's builtin PKI-DH,
// Access-Permissions and AES-GCM-GMAC plugins).

#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/DataReaderListener.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/topic/TopicDataType.hpp>
#include <fastdds/dds/topic/TypeSupport.hpp>
#include <fastdds/rtps/transport/UDPv4TransportDescriptor.h>
#include <fastdds/rtps/transport/shared_mem/SharedMemTransportDescriptor.h>
#include <fastrtps/utils/IPLocator.h>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <iostream>
#include <map>
#include <memory>
#include <mutex>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

using namespace eprosima::fastdds::dds;
using eprosima::fastrtps::rtps::InstanceHandle_t;
using eprosima::fastrtps::rtps::IPLocator;
using eprosima::fastrtps::rtps::Locator_t;
using eprosima::fastrtps::rtps::SerializedPayload_t;

namespace {

struct Raw {
  std::vector<unsigned char> bytes;  // the whole serialized payload, encapsulation first
};

class RawType : public TopicDataType {
 public:
  explicit RawType(const std::string& name) {
    setName(name.c_str());
    m_typeSize = 1024;  // the first allocation; unbounded types grow, as rmw_fastrtps's do
    m_isGetKeyDefined = false;
    auto_fill_type_information(false);
    auto_fill_type_object(false);
  }
  bool serialize(void* data, SerializedPayload_t* payload) override {
    const auto& bytes = static_cast<Raw*>(data)->bytes;
    if (bytes.size() < 4 || payload->max_size < bytes.size()) return false;
    std::memcpy(payload->data, bytes.data(), bytes.size());
    payload->length = static_cast<uint32_t>(bytes.size());
    payload->encapsulation = bytes[1] == 1 ? CDR_LE : CDR_BE;
    return true;
  }
  bool deserialize(SerializedPayload_t* payload, void* data) override {
    static_cast<Raw*>(data)->bytes.assign(payload->data, payload->data + payload->length);
    return true;
  }
  std::function<uint32_t()> getSerializedSizeProvider(void* data) override {
    return [data] { return static_cast<uint32_t>(static_cast<Raw*>(data)->bytes.size()); };
  }
  void* createData() override { return new Raw(); }
  void deleteData(void* data) override { delete static_cast<Raw*>(data); }
  bool getKey(void*, InstanceHandle_t*, bool) override { return false; }
};

// The enclave's files as rmw_fastrtps hands them to Fast DDS's security plugins; the
// enclave's name.
std::string apply_security(DomainParticipantQos& qos) {
  const char* enable = std::getenv("ROS_SECURITY_ENABLE");
  const char* keystore = std::getenv("ROS_SECURITY_KEYSTORE");
  const char* name = std::getenv("ROS_SECURITY_ENCLAVE_OVERRIDE");
  const std::string enclave = name ? name : "/";
  if (!enable || std::string(enable) != "true" || !keystore) return enclave;
  const std::string dir = std::string("file://") + keystore + "/enclaves" + enclave + "/";
  auto& p = qos.properties().properties();
  const std::string auth = "dds.sec.auth.builtin.PKI-DH.";
  const std::string access = "dds.sec.access.builtin.Access-Permissions.";
  p.emplace_back("dds.sec.auth.plugin", "builtin.PKI-DH");
  p.emplace_back(auth + "identity_ca", dir + "identity_ca.cert.pem");
  p.emplace_back(auth + "identity_certificate", dir + "cert.pem");
  p.emplace_back(auth + "private_key", dir + "key.pem");
  p.emplace_back("dds.sec.access.plugin", "builtin.Access-Permissions");
  p.emplace_back(access + "permissions_ca", dir + "permissions_ca.cert.pem");
  p.emplace_back(access + "governance", dir + "governance.p7s");
  p.emplace_back(access + "permissions", dir + "permissions.p7s");
  p.emplace_back("dds.sec.crypto.plugin", "builtin.AES-GCM-GMAC");
  return enclave;
}

DomainParticipant* localhost_participant() {
  const char* domain = std::getenv("ROS_DOMAIN_ID");
  DomainParticipantQos qos = PARTICIPANT_QOS_DEFAULT;
  const std::string enclave_name = apply_security(qos);
  auto& builtin = qos.wire_protocol().builtin;
  builtin.metatrafficMulticastLocatorList.clear();
  builtin.metatrafficUnicastLocatorList.push_back(Locator_t());
  qos.transport().use_builtin_transports = false;
  // FASTDDS_BUILTIN_TRANSPORTS=UDPv4, as Fast DDS 2.13 and later read it: no shared memory, so
  // that two Fast DDS peers meet over UDP as ours and Fast DDS do (the benchmark's baseline).
  const char* transports = std::getenv("FASTDDS_BUILTIN_TRANSPORTS");
  if (!transports || std::string(transports) != "UDPv4")
    qos.transport().user_transports.push_back(
        std::make_shared<eprosima::fastdds::rtps::SharedMemTransportDescriptor>());
  auto udp = std::make_shared<eprosima::fastdds::rtps::UDPv4TransportDescriptor>();
  udp->maxInitialPeersRange = 32;
  udp->interfaceWhiteList.emplace_back("127.0.0.1");
  qos.transport().user_transports.push_back(udp);
  Locator_t localhost;
  IPLocator::setIPv4(localhost, "127.0.0.1");
  builtin.initialPeersList.push_back(localhost);
  builtin.readerHistoryMemoryPolicy =
      eprosima::fastrtps::rtps::PREALLOCATED_WITH_REALLOC_MEMORY_MODE;
  builtin.writerHistoryMemoryPolicy =
      eprosima::fastrtps::rtps::PREALLOCATED_WITH_REALLOC_MEMORY_MODE;
  const std::string enclave = "enclave=" + enclave_name + ";";
  qos.user_data().setValue(std::vector<eprosima::fastrtps::rtps::octet>(enclave.begin(), enclave.end()));
  qos.name("/");
  return DomainParticipantFactory::get_instance()->create_participant(
      domain ? std::atoi(domain) : 0, qos);
}

template <typename Qos>
bool apply_profile(const std::string& profile, Qos& qos) {
  qos.history().kind = KEEP_LAST_HISTORY_QOS;
  qos.endpoint().history_memory_policy =
      eprosima::fastrtps::rtps::PREALLOCATED_WITH_REALLOC_MEMORY_MODE;
  if (profile == "reliable") {
    qos.reliability().kind = RELIABLE_RELIABILITY_QOS;
    qos.durability().kind = VOLATILE_DURABILITY_QOS;
    qos.history().depth = 10;
  } else if (profile == "sensor_data") {
    qos.reliability().kind = BEST_EFFORT_RELIABILITY_QOS;
    qos.durability().kind = VOLATILE_DURABILITY_QOS;
    qos.history().depth = 5;
  } else if (profile == "latched") {
    qos.reliability().kind = RELIABLE_RELIABILITY_QOS;
    qos.durability().kind = TRANSIENT_LOCAL_DURABILITY_QOS;
    qos.history().depth = 1;
  } else {
    return false;
  }
  return true;
}

Topic* ros_topic(DomainParticipant* participant, const std::string& name, const std::string& type) {
  if (!participant->find_type(type)) TypeSupport(new RawType(type)).register_type(participant);
  return participant->create_topic("rt" + name, type, TOPIC_QOS_DEFAULT);
}

std::string to_hex(const std::vector<unsigned char>& bytes) {
  static const char digits[] = "0123456789abcdef";
  std::string out(bytes.size() * 2, '0');
  for (size_t i = 0; i < bytes.size(); ++i) {
    out[2 * i] = digits[bytes[i] >> 4];
    out[2 * i + 1] = digits[bytes[i] & 15];
  }
  return out;
}

bool from_hex(const std::string& hex, std::vector<unsigned char>& bytes) {
  if (hex.size() % 2) return false;
  bytes.resize(hex.size() / 2);
  for (size_t i = 0; i < bytes.size(); ++i) {
    char pair[3] = {hex[2 * i], hex[2 * i + 1], 0};
    char* end = nullptr;
    bytes[i] = static_cast<unsigned char>(std::strtoul(pair, &end, 16));
    if (end != pair + 2) return false;
  }
  return true;
}

int64_t unix_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

// The stamp of the std_msgs/Header a message begins with, in nanoseconds since the epoch.
int64_t header_stamp_ns(const std::vector<unsigned char>& bytes) {
  if (bytes.size() < 12) return 0;
  const bool little = bytes[1] == 1;
  auto u32 = [&](size_t at) {
    uint32_t v = 0;
    for (int k = 0; k < 4; ++k) v |= uint32_t(bytes[at + (little ? k : 3 - k)]) << (8 * k);
    return v;
  };
  return int64_t(int32_t(u32(4))) * 1000000000 + u32(8);
}

class Printer : public DataReaderListener {
 public:
  Printer(std::string topic, long wanted, bool stamps, std::mutex& out)
      : wanted(wanted), topic_(std::move(topic)), stamps_(stamps), out_(out) {}
  void on_data_available(DataReader* reader) override {
    Raw raw;
    SampleInfo info;
    while (reader->take_next_sample(&raw, &info) == ReturnCode_t::RETCODE_OK) {
      if (!info.valid_data) continue;
      const int64_t now = unix_ns();
      std::lock_guard<std::mutex> lock(out_);
      std::cout << topic_ << ' ' << now << ' ';
      if (stamps_)
        std::cout << header_stamp_ns(raw.bytes) << ' ' << raw.bytes.size();
      else
        std::cout << to_hex(raw.bytes);
      std::cout << '\n' << std::flush;
      ++count;
    }
  }
  const long wanted;
  std::atomic<long> count{0};

 private:
  std::string topic_;
  bool stamps_;
  std::mutex& out_;
};

int subscribe(const std::vector<std::string>& specs, long count, double timeout, bool stamps) {
  DomainParticipant* participant = localhost_participant();
  if (!participant) return 2;
  Subscriber* subscriber = participant->create_subscriber(SUBSCRIBER_QOS_DEFAULT);
  std::mutex out;
  std::vector<std::unique_ptr<Printer>> printers;
  for (const auto& spec : specs) {
    const auto eq = spec.find('=');
    if (eq == std::string::npos) {
      std::cerr << "not TOPIC=TYPE[@QOS][=COUNT]: " << spec << '\n';
      return 2;
    }
    const std::string name = spec.substr(0, eq);
    std::string type = spec.substr(eq + 1), profile = "reliable";
    long wanted = count;
    if (const auto second = type.find('='); second != std::string::npos) {
      wanted = std::atol(type.c_str() + second + 1);
      type.resize(second);
    }
    if (const auto at = type.find('@'); at != std::string::npos) {
      profile = type.substr(at + 1);
      type.resize(at);
    }
    DataReaderQos qos = DATAREADER_QOS_DEFAULT;
    if (!apply_profile(profile, qos)) {
      std::cerr << "unknown QoS profile " << profile << '\n';
      return 2;
    }
    printers.push_back(std::make_unique<Printer>(name, wanted, stamps, out));
    subscriber->create_datareader(ros_topic(participant, name, type), qos, printers.back().get());
  }
  {
    std::lock_guard<std::mutex> lock(out);
    std::cout << "ready\n" << std::flush;
  }
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout);
  auto all_in = [&] {
    for (const auto& p : printers)
      if (p->count < p->wanted) return false;
    return true;
  };
  while (!all_in() && std::chrono::steady_clock::now() < deadline)
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  const bool complete = all_in();
  if (!complete) {
    for (size_t i = 0; i < printers.size(); ++i)
      std::cerr << specs[i] << ": " << printers[i]->count << " of " << printers[i]->wanted << '\n';
  }
  subscriber->set_listener(nullptr);
  participant->delete_contained_entities();
  DomainParticipantFactory::get_instance()->delete_participant(participant);
  return complete ? 0 : 3;
}

// Whether a reader matches `writer` within `timeout` seconds.
bool wait_for_reader(DataWriter* writer, double timeout) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout);
  PublicationMatchedStatus status;
  while (writer->get_publication_matched_status(status) == ReturnCode_t::RETCODE_OK &&
         status.current_count == 0) {
    if (std::chrono::steady_clock::now() > deadline) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return true;
}

int publish(double timeout) {
  DomainParticipant* participant = localhost_participant();
  if (!participant) return 2;
  Publisher* publisher = participant->create_publisher(PUBLISHER_QOS_DEFAULT);
  std::map<std::string, DataWriter*> writers;
  std::vector<std::pair<DataWriter*, Raw>> messages;
  std::string line;
  while (std::getline(std::cin, line)) {
    if (line.empty()) continue;
    std::istringstream fields(line);
    std::string name, type, profile, hex;
    fields >> name >> type >> profile >> hex;
    Raw raw;
    if (!from_hex(hex, raw.bytes) || raw.bytes.size() < 4) {
      std::cerr << "not TOPIC TYPE QOS HEX_PAYLOAD: " << line.substr(0, 80) << '\n';
      return 2;
    }
    auto& writer = writers[name];
    if (!writer) {
      DataWriterQos qos = DATAWRITER_QOS_DEFAULT;
      if (!apply_profile(profile, qos)) {
        std::cerr << "unknown QoS profile " << profile << '\n';
        return 2;
      }
      writer = publisher->create_datawriter(ros_topic(participant, name, type), qos);
    }
    messages.emplace_back(writer, std::move(raw));
  }
  for (const auto& [name, writer] : writers) {
    if (!wait_for_reader(writer, timeout)) {
      std::cerr << "no subscriber matched " << name << '\n';
      return 2;
    }
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(300));  // the reader's side of matching
  for (auto& [writer, raw] : messages) writer->write(&raw);
  bool acknowledged = true;
  for (const auto& [name, writer] : writers) {
    if (writer->wait_for_acknowledgments(eprosima::fastrtps::Duration_t(5, 0)) !=
        ReturnCode_t::RETCODE_OK) {
      std::cerr << "not every sample on " << name << " was acknowledged\n";
      acknowledged = false;
    }
  }
  participant->delete_contained_entities();
  DomainParticipantFactory::get_instance()->delete_participant(participant);
  return acknowledged ? 0 : 4;
}

// A sensor_msgs/Image in little-endian CDR, encapsulation header first.
class ImageCdr {
 public:
  ImageCdr(uint32_t size) {
    bytes_ = {0, 1, 0, 0};
    u32(0), u32(0);  // the stamp, set by stamp()
    text("bench");
    u32(size), u32(size);
    text("rgb8");
    bytes_.push_back(0);  // is_bigendian
    u32(size * 3);
    u32(size * size * 3);
    for (uint32_t i = 0; i < size * size * 3; ++i) bytes_.push_back(static_cast<unsigned char>(i % 251));
  }
  Raw stamped(int64_t ns) {
    Raw raw{bytes_};
    const uint32_t sec = uint32_t(ns / 1000000000), nanosec = uint32_t(ns % 1000000000);
    for (int k = 0; k < 4; ++k) {
      raw.bytes[4 + k] = static_cast<unsigned char>(sec >> (8 * k));
      raw.bytes[8 + k] = static_cast<unsigned char>(nanosec >> (8 * k));
    }
    return raw;
  }

 private:
  void u32(uint32_t v) {
    while ((bytes_.size() - 4) % 4) bytes_.push_back(0);  // CDR aligns from after the header
    for (int k = 0; k < 4; ++k) bytes_.push_back(static_cast<unsigned char>(v >> (8 * k)));
  }
  void text(const std::string& t) {
    u32(uint32_t(t.size() + 1));
    bytes_.insert(bytes_.end(), t.begin(), t.end());
    bytes_.push_back(0);
  }
  std::vector<unsigned char> bytes_;
};

int publish_images(long streams, uint32_t size, double rate, long count, double timeout) {
  DomainParticipant* participant = localhost_participant();
  if (!participant) return 2;
  Publisher* publisher = participant->create_publisher(PUBLISHER_QOS_DEFAULT);
  DataWriterQos qos = DATAWRITER_QOS_DEFAULT;
  apply_profile("reliable", qos);
  std::vector<DataWriter*> writers;
  for (long k = 0; k < streams; ++k)
    writers.push_back(publisher->create_datawriter(
        ros_topic(participant, "/bench/image_" + std::to_string(k), "sensor_msgs::msg::dds_::Image_"),
        qos));
  for (auto* writer : writers) {
    if (!wait_for_reader(writer, timeout)) {
      std::cerr << "no subscriber matched the benchmark streams\n";
      return 2;
    }
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  ImageCdr image(size);
  const auto start = std::chrono::steady_clock::now();
  for (long i = 0; i < count; ++i) {
    std::this_thread::sleep_until(start + std::chrono::duration<double>(i / rate));
    for (auto* writer : writers) {
      Raw raw = image.stamped(unix_ns());
      writer->write(&raw);
    }
  }
  for (auto* writer : writers) writer->wait_for_acknowledgments(eprosima::fastrtps::Duration_t(10, 0));
  participant->delete_contained_entities();
  DomainParticipantFactory::get_instance()->delete_participant(participant);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  const std::string mode = argc > 1 ? argv[1] : "";
  std::vector<std::string> specs;
  long count = 1, streams = 1, size = 512;
  double timeout = 30, rate = 30;
  bool stamps = false;
  for (int i = 2; i < argc; ++i) {
    const std::string arg = argv[i];
    const bool valued = i + 1 < argc;
    if (arg == "--count" && valued) {
      count = std::atol(argv[++i]);
    } else if (arg == "--timeout" && valued) {
      timeout = std::atof(argv[++i]);
    } else if (arg == "--streams" && valued) {
      streams = std::atol(argv[++i]);
    } else if (arg == "--size" && valued) {
      size = std::atol(argv[++i]);
    } else if (arg == "--rate" && valued) {
      rate = std::atof(argv[++i]);
    } else if (arg == "--stamps") {
      stamps = true;
    } else {
      specs.push_back(arg);
    }
  }
  if (mode == "sub" && !specs.empty()) return subscribe(specs, count, timeout, stamps);
  if (mode == "pub" && specs.empty()) return publish(timeout);
  if (mode == "images" && specs.empty() && streams > 0 && size > 0 && rate > 0)
    return publish_images(streams, uint32_t(size), rate, count, timeout);
  std::cerr << "usage: fastdds_peer sub TOPIC=TYPE[@QOS][=COUNT]... [--count N] [--timeout S] [--stamps]\n"
               "       fastdds_peer pub [--timeout S] < lines of TOPIC TYPE QOS HEX_PAYLOAD\n"
               "       fastdds_peer images --streams N --size S --rate HZ --count C [--timeout S]\n";
  return 2;
}
