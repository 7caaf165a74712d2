// Free views in the session machine (issue 24): after the placements, one shot each seen by its
// camera only, prompted with the guidance's words, kept as free views, not counted by the
// accepted-views gate, and never seated on a pin group.
#include <gtest/gtest.h>

#include "daemon/spancald/session_machine.hpp"
#include "solution_fixture.hpp"

namespace spancal::daemon {
namespace {

template <class A>
const A* first(const Reply& r) {
  for (const auto& a : r.actions)
    if (const A* x = std::get_if<A>(&a)) return x;
  return nullptr;
}

// One placement seen by cam1 and cam2, then two free views of cam2 and one of cam1.
SessionMachine machineWithFreeViews(int min_views_per_camera) {
  std::vector<PlanPlacement> plan = {{"attitude {k} of {n}", {{"A", {"cam1"}}, {"B", {"cam2"}}}},
                                     {"", {{"", {"cam2"}}}, 0},
                                     {"", {{"", {"cam2"}}}, 1},
                                     {"", {{"", {"cam1"}}}, 2}};
  QualityGates g;
  g.min_views_per_camera = min_views_per_camera;
  SessionBehaviour b;
  b.confirm_holdoff = std::chrono::milliseconds(0);
  return SessionMachine(plan, {"cam1", "cam2"}, g, b);
}

Reply shoot(SessionMachine& m, std::int64_t& t, std::vector<act::Capture>* captures,
            std::vector<act::Keep>* keeps) {
  t += 1'000'000'000;
  const Reply c = m.handle(ev::Confirm{"foot_switch", t});
  const auto* cap = first<act::Capture>(c);
  EXPECT_NE(cap, nullptr) << c.message;
  if (!cap) return c;
  captures->push_back(*cap);
  std::vector<ViewOutcome> views;
  for (const auto& cam : cap->cameras) views.push_back({cam, true, 49, ""});
  const Reply d = m.handle(ev::Detected{cap->serial, views});
  if (const auto* k = first<act::Keep>(d)) keeps->push_back(*k);
  return d;
}

TEST(SessionMachineFreeViews, PromptedCapturedAndKeptAsFreeViews) {
  SessionMachine m = machineWithFreeViews(1);
  const Reply s = m.handle(ev::Start{"client", "sess-1"});
  ASSERT_FALSE(s.actions.empty());
  EXPECT_NE(std::get<act::Say>(s.actions[0]).text.find("1 placement and 3 free views"),
            std::string::npos)
      << std::get<act::Say>(s.actions[0]).text;
  EXPECT_NE(s.message.find("placement 1 of 1, group A"), std::string::npos) << s.message;
  std::int64_t t = 0;
  std::vector<act::Capture> caps;
  std::vector<act::Keep> keeps;
  shoot(m, t, &caps, &keeps);
  const Reply after_placement = shoot(m, t, &caps, &keeps);
  // The first free view's prompt: the guidance's, numbered among cam2's free views.
  EXPECT_NE(after_placement.message.find("free view 1 of 3 (cam2): free view 1 of 2 of cam2"),
            std::string::npos)
      << after_placement.message;
  EXPECT_NE(after_placement.message.find("top-left corner, tilted 30-45°"), std::string::npos)
      << after_placement.message;
  SessionStatus st = m.status();
  EXPECT_EQ(st.free_view, 0);
  EXPECT_EQ(st.free_views, 3);
  EXPECT_NE(st.prompt.find("free view 1 of 2 of cam2"), std::string::npos) << st.prompt;
  // A seated contact is not how a free view is confirmed.
  const Reply seated = m.handle(ev::Confirm{"seated_A", t + 1'000'000'000, "A"});
  EXPECT_FALSE(seated.accepted);
  EXPECT_NE(seated.message.find("free view 1 of 3 (cam2) is held freely"), std::string::npos)
      << seated.message;
  shoot(m, t, &caps, &keeps);
  const Reply second = shoot(m, t, &caps, &keeps);
  EXPECT_NE(second.message.find("free view 1 of 1 of cam1"), std::string::npos) << second.message;
  const Reply last = shoot(m, t, &caps, &keeps);
  ASSERT_NE(first<act::Solve>(last), nullptr) << last.message;
  ASSERT_EQ(caps.size(), 5u);
  EXPECT_EQ(caps[1].free_view, -1);
  EXPECT_EQ(caps[2].free_view, 0);
  EXPECT_EQ(caps[2].cameras, std::vector<std::string>{"cam2"});
  EXPECT_EQ(caps[4].free_view, 2);
  EXPECT_EQ(caps[4].cameras, std::vector<std::string>{"cam1"});
  ASSERT_EQ(keeps.size(), 5u);
  EXPECT_EQ(keeps[0].free_view, -1);
  EXPECT_EQ(keeps[3].free_view, 1);
  EXPECT_EQ(keeps[3].placement, 2);
}

TEST(SessionMachineFreeViews, TheAcceptedViewsGateCountsPlacementViewsOnly) {
  // cam2 has 1 placement view and 2 free views: a gate of 2 views per camera fails on it.
  SessionMachine m = machineWithFreeViews(2);
  m.handle(ev::Start{"client", "sess-2"});
  std::int64_t t = 0;
  std::vector<act::Capture> caps;
  std::vector<act::Keep> keeps;
  Reply r;
  for (int k = 0; k < 5; ++k) r = shoot(m, t, &caps, &keeps);
  const auto* solve = first<act::Solve>(r);
  ASSERT_NE(solve, nullptr) << r.message;
  SolveOutcome o;
  o.ok = true;
  o.solution = spancal::testing::testSolution(1);
  const Reply solved = m.handle(ev::Solved{solve->job, o});
  EXPECT_EQ(first<act::Commit>(solved), nullptr) << solved.message;
  EXPECT_NE(solved.message.find("rejected by the quality gates"), std::string::npos)
      << solved.message;
}

}  // namespace
}  // namespace spancal::daemon
