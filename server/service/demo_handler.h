// Demonstrations into the store (thesis 4.3): the library service's LibraryAddDemonstration.
#pragma once

#include "idl/dds/services.h"
#include "idl/status.h"
#include "server/service/libraries.h"

namespace trajlib::service {

/// Answers LibraryAddDemonstration (idl/trajlib.idl): `req.payload` a records.Recording,
/// `req.name` the library, `req.environment_id` the terrain (in the store), `req.whole` to keep
/// the recording as one behaviour.
///
/// Nothing the client did is trusted: the recording is checked again (RecordingFromRecord: the
/// columns, time one period apart, finite numbers, unit quaternions, joint limits), its feet in
/// contact against the named terrain (CheckOnTerrain), and cut into steps (Segment). The steps
/// become one trajectory of library `req.name` (BehaviourTrajectory: a segment per step, its
/// state the four feet at the step's start, the whole step as its behaviour) in one journaled
/// transaction, which also creates the library when it does not exist (kind "behaviour", robot
/// dog, the dog metric, environment_id the terrain). The library in memory is rebuilt from the
/// store within that transaction and installed after it, so the next policy query answers from
/// the new steps.
///
/// Sets rep->payload to records.DemonstrationAdded and rep->version to the library's new
/// version. Errors (nothing is stored): kInvalidArgument for a bad library or terrain name, a
/// payload that is no records.Recording, a malformed recording (naming the row: "recording
/// 'demo.csv': row 17 (t 0.17 s): ..."), feet off the terrain, no touchdown, a note over
/// storage::kMaxNoteBytes; kFailedPrecondition when the terrain is not in the store, or the
/// library exists but is not a dog "behaviour" library of that terrain; the store's errors.
///
/// Thread-safety: as the library handler's (takes LibraryState::mutations() to store).
Status AddDemonstration(LibraryState* libraries, const trajlib_LibraryRequest& req,
                        trajlib_LibraryReply* rep);

}  // namespace trajlib::service
