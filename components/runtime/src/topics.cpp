#include <rc/runtime/topics.hpp>

namespace rc::runtime {

IceStorm::TopicManagerPrxPtr topicManager(Component& c) {
  return c.proxy<IceStorm::TopicManagerPrx>("TopicManager.Proxy",
                                            "the IceStorm TopicManager, e.g. 'IceStorm/TopicManager:tcp -h 127.0.0.1 -p 9999'");
}

IceStorm::TopicPrxPtr retrieveTopic(const IceStorm::TopicManagerPrxPtr& tm, const std::string& name) {
  for (int attempt = 0; attempt < 3; ++attempt) {
    try {
      return tm->retrieve(name);
    } catch (const IceStorm::NoSuchTopic&) {
      try {
        return tm->create(name);
      } catch (const IceStorm::TopicExists&) {
        // Another component created it meanwhile: retrieve again.
      }
    }
  }
  throw std::runtime_error("cannot retrieve or create topic " + name);
}

namespace {
std::string rcnodeHint(Component& c) {
  return "TopicManager.Proxy '" + c.config().str("TopicManager.Proxy", "") + "' unreachable";
}
}  // namespace

// ---------------- publisher ----------------

TopicPublisher::TopicPublisher(Component& c, std::string topic) : c_(c), topic_(std::move(topic)) {
  topicManager(c_);  // validates the key now: a missing key is a start-up error, not a crash later
  c_.addMaintenance([this] {
    std::lock_guard<std::mutex> lock(mutex_);
    if (!publisher_ && backoff_.due()) attach();
  });
}

void TopicPublisher::attach() {
  try {
    auto tm = topicManager(c_)->ice_timeout(2000);
    auto topic = retrieveTopic(Ice::uncheckedCast<IceStorm::TopicManagerPrx>(tm), topic_);
    publisher_ = topic->getPublisher()->ice_oneway();
    backoff_.succeed();
    if (warned_) info("topic ", topic_, ": IceStorm reachable again, publishing");
    else info("topic ", topic_, ": publishing");
    warned_ = false;
  } catch (const std::exception& e) {
    const double d = backoff_.fail();
    if (!warned_)
      warn("topic ", topic_, ": ", rcnodeHint(c_), " (", describe(e), "); start rcnode (tools/rcnode); retrying every ",
           d, "..5 s");
    warned_ = true;
  }
}

Ice::ObjectPrxPtr TopicPublisher::raw() {
  std::lock_guard<std::mutex> lock(mutex_);
  if (!publisher_ && backoff_.due()) attach();
  return publisher_;
}

void TopicPublisher::failed(const std::exception& e) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (!publisher_) return;
  publisher_ = nullptr;
  const double d = backoff_.fail();
  warn("topic ", topic_, ": publishing failed (", describe(e), "); looking the topic up again in ", d, " s");
  warned_ = true;
}

bool TopicPublisher::connected() {
  std::lock_guard<std::mutex> lock(mutex_);
  return publisher_ != nullptr;
}

// ---------------- subscriber ----------------

TopicSubscriber::TopicSubscriber(Component& c, std::string topic, Ice::ObjectAdapterPtr adapter, Ice::ObjectPtr servant)
    : c_(c), topic_(std::move(topic)) {
  topicManager(c_);
  // Two-way: IceStorm refuses reliability "ordered" for a oneway subscriber (BadQoS).
  subscriber_ = adapter->addWithUUID(servant);
  c_.addMaintenance([this] { maintain(); });
}

bool TopicSubscriber::subscribed() {
  std::lock_guard<std::mutex> lock(mutex_);
  return topic_prx_ != nullptr;
}

void TopicSubscriber::maintain() {
  std::lock_guard<std::mutex> lock(mutex_);
  const auto now = std::chrono::steady_clock::now();
  if (topic_prx_) {
    // Still subscribed? After an rcnode restart the topic is new and does not know us.
    if (now < next_check_) return;
    next_check_ = now + std::chrono::seconds(2);
    try {
      auto subs = topic_prx_->ice_timeout(2000)->getSubscribers();
      for (auto& s : subs)
        if (s == subscriber_->ice_getIdentity()) return;
      warn("topic ", topic_, ": subscription lost (rcnode restarted?); subscribing again");
    } catch (const std::exception& e) {
      warn("topic ", topic_, ": IceStorm unreachable (", describe(e), "); will subscribe again when it is back");
      warned_ = true;
    }
    topic_prx_ = nullptr;
  }
  if (!backoff_.due()) return;
  try {
    auto tm = Ice::uncheckedCast<IceStorm::TopicManagerPrx>(topicManager(c_)->ice_timeout(2000));
    auto topic = retrieveTopic(tm, topic_);
    try {
      topic->subscribeAndGetPublisher({{"reliability", "ordered"}}, subscriber_);
    } catch (const IceStorm::AlreadySubscribed&) {
    }
    topic_prx_ = topic;
    backoff_.succeed();
    next_check_ = now + std::chrono::seconds(2);
    info("topic ", topic_, ": subscribed", warned_ ? " again" : "");
    warned_ = false;
  } catch (const std::exception& e) {
    const double d = backoff_.fail();
    if (!warned_)
      warn("topic ", topic_, ": ", rcnodeHint(c_), " (", describe(e), "); start rcnode (tools/rcnode); retrying every ",
           d, "..5 s");
    warned_ = true;
  }
}

}  // namespace rc::runtime
