// The one table of source schemes: what each scheme is, and what open_source, is_live_source,
// resolve_source and --help read from it.
#include <algorithm>
#include <memory>
#include <set>
#include <string>

#include <gtest/gtest.h>

#include "firmware/sources.hpp"

namespace sf::fw {
namespace {

TEST(SourceSchemes, EveryContractSchemeIsInTheTableOnceWithHelpAndAnOpener) {
  std::set<std::string> names;
  for (const SourceScheme& scheme : source_schemes()) {
    EXPECT_TRUE(names.insert(scheme.name).second) << scheme.name << " twice";
    EXPECT_NE(scheme.open, nullptr) << scheme.name;
    EXPECT_STRNE(scheme.help, "") << scheme.name;
    EXPECT_EQ(std::string(scheme.usage).rfind(scheme.name, 0), 0u) << scheme.usage << " starts with its name";
    EXPECT_EQ(scheme.hardware, scheme.hardware && scheme.enumerate != nullptr) << scheme.name << " lists devices";
  }
  // CONTRACTS.md's --source schemes, and the two the firmware adds (auto, flaky).
  for (const char* name : {"synthetic", "tum", "oni", "openni2", "freenect", "v4l2", "folder", "auto", "flaky"})
    EXPECT_EQ(names.count(name), 1u) << name;
}

TEST(SourceSchemes, HelpHasOneLinePerScheme) {
  const std::string help = source_schemes_help();
  for (const SourceScheme& scheme : source_schemes()) {
    EXPECT_NE(help.find(std::string("  ") + scheme.usage + " "), std::string::npos) << scheme.usage;
    EXPECT_NE(help.find(scheme.help), std::string::npos) << scheme.name;
  }
  EXPECT_EQ(static_cast<std::size_t>(std::count(help.begin(), help.end(), '\n')), source_schemes().size());
}

TEST(SourceSchemes, CamerasAreLiveAndFilesAreNot) {
  for (const char* uri : {"tum:/data/x", "folder:/data/x", "oni:take.oni", "synthetic:tabletop", "synthetic",
                          "flaky:disconnect_at=3@synthetic:tabletop", "nosuch:x"})
    EXPECT_FALSE(is_live_source(uri)) << uri;
  for (const char* uri : {"openni2", "openni2:1d27/0601@1/4", "v4l2:/dev/video0", "auto"})
    EXPECT_TRUE(is_live_source(uri)) << uri;
}

TEST(SourceSchemes, UnknownSchemeIsOneQuotedLineNamingEveryScheme) {
  std::unique_ptr<hal::DepthSensor> sensor;
  const Status s = open_source("bogus:a\nb", {}, sensor);
  EXPECT_EQ(s.code(), StatusCode::invalid_argument);
  EXPECT_EQ(s.message().find('\n'), std::string::npos) << s.message();
  EXPECT_EQ(s.message().rfind("source 'bogus:a\\nb': unknown scheme (use ", 0), 0u) << s.message();
  for (const SourceScheme& scheme : source_schemes())
    EXPECT_NE(s.message().find(scheme.usage), std::string::npos) << scheme.usage;
  EXPECT_EQ(sensor, nullptr);
}

TEST(SourceSchemes, ResolveKeepsAnyUriButAutoAndAutoTakesNoArgument) {
  std::string resolved;
  ASSERT_TRUE(resolve_source("tum:/data/x", resolved));
  EXPECT_EQ(resolved, "tum:/data/x");
  const Status s = resolve_source("auto:x", resolved);
  EXPECT_EQ(s.code(), StatusCode::invalid_argument);
  EXPECT_EQ(s.message(), "source 'auto:x': auto takes no argument");
}

TEST(SourceSchemes, BareSyntheticOpensTheDefaultScene) {
  std::unique_ptr<hal::DepthSensor> sensor;
  ASSERT_TRUE(open_source("synthetic", {}, sensor));
  ASSERT_NE(sensor, nullptr);
  pipe::Intrinsics K;
  EXPECT_TRUE(sensor->intrinsics(K));
  EXPECT_EQ(K.width, 640);
}

TEST(SourceSchemes, FileSourcesHaveNoUsbDevice) {
  hal::usb::UsbDeviceInfo device;
  const Status s = usb_device_for_source("tum:/data/x", device);
  EXPECT_EQ(s.code(), StatusCode::not_found);
  EXPECT_EQ(s.message(), "source 'tum:/data/x' has no USB device");
}

}  // namespace
}  // namespace sf::fw
