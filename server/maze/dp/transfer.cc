// Transfer of maze policies through local features (thesis 2.3.2).
#include "server/maze/dp/transfer.h"

namespace trajlib::maze::dp {
namespace {

bool AllHole(const MazeMdp& mdp, uint32_t s) {
  for (int a = 0; a < mdp.num_actions(); ++a) {
    if (mdp.transition(s, a).base != Transition::kHole) return false;
  }
  return true;
}

}  // namespace

StatusOr<LocalPairs> DescribeSolvedMaze(const MazeMdp& mdp, const LocalFeatures& features,
                                        const std::vector<uint8_t>& policy,
                                        const ValueFunction& value, bool goal_valued_only) {
  const size_t n = mdp.num_states();
  if (policy.size() != n || value.values.size() != n || value.from_goal.size() != n) {
    return Status::InvalidArgument("DescribeSolvedMaze: sizes do not match the MDP");
  }
  LocalPairs out;
  out.dim = features.dim();
  std::vector<float> f(static_cast<size_t>(out.dim));
  const double max_force = mdp.params().max_force;
  for (uint32_t s = 0; s < n; ++s) {
    if (goal_valued_only && (value.from_goal[s] < 0.5f || AllHole(mdp, s))) continue;
    const LocalFrame frame = features.Compute(mdp.grid().StateOf(s), f.data());
    out.features.insert(out.features.end(), f.begin(), f.end());
    out.actions.push_back(ToLocalAction(frame, mdp.actions()[policy[s]], max_force));
  }
  return out;
}

Status AddPairs(const LocalPairs& pairs, PolicyClassifier* classifier) {
  if (pairs.dim != classifier->dim()) return Status::InvalidArgument("AddPairs: dims differ");
  classifier->Reserve(classifier->size() + pairs.size());
  for (size_t i = 0; i < pairs.size(); ++i) {
    TRAJLIB_RETURN_IF_ERROR(
        classifier->Add(&pairs.features[i * static_cast<size_t>(pairs.dim)], pairs.actions[i]));
  }
  return Status::Ok();
}

MazeDescription DescribeMaze(const MazeMdp& mdp, const LocalFeatures& features) {
  const size_t n = mdp.num_states();
  MazeDescription out;
  out.dim = features.dim();
  out.features.resize(n * static_cast<size_t>(out.dim));
  out.frames.resize(2 * n);
  for (uint32_t s = 0; s < n; ++s) {
    const LocalFrame frame =
        features.Compute(mdp.grid().StateOf(s), &out.features[s * static_cast<size_t>(out.dim)]);
    out.frames[2 * s] = static_cast<float>(frame.forward.x());
    out.frames[2 * s + 1] = static_cast<float>(frame.forward.y());
  }
  return out;
}

StatusOr<std::vector<uint8_t>> InitialPolicy(const MazeMdp& mdp, const MazeDescription& d,
                                             const PolicyClassifier& classifier) {
  const size_t n = mdp.num_states();
  if (d.dim != classifier.dim() || d.features.size() != n * static_cast<size_t>(d.dim) ||
      d.frames.size() != 2 * n) {
    return Status::InvalidArgument("InitialPolicy: description does not match");
  }
  std::vector<uint8_t> policy(n, 0);
  const double max_force = mdp.params().max_force;
  for (size_t s = 0; s < n; ++s) {
    TRAJLIB_ASSIGN_OR_RETURN(const LocalAction a,
                             classifier.Query(&d.features[s * static_cast<size_t>(d.dim)]));
    const LocalFrame frame =
        LocalFrame::Along(Eigen::Vector2d(d.frames[2 * s], d.frames[2 * s + 1]));
    policy[s] =
        static_cast<uint8_t>(NearestAction(mdp.actions(), FromLocalAction(frame, a, max_force)));
  }
  return policy;
}

}  // namespace trajlib::maze::dp
