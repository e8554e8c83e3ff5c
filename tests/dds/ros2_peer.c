/* A ROS 2 node's DDS side, for tests/drcd_ros2_naming_test.sh: creates its
 * reader and writer the way rmw_cyclonedds (ROS 2 Humble/Jazzy) does for a
 * node in the root namespace that publishes drc/msg/StateMeasurement on
 * /drc_state and subscribes to drc/msg/ControlAction on /drc_control with
 * the default QoS profile, then steps a drcd controller once.
 *
 * What rmw_cyclonedds does, restated here (the test links nothing of drc):
 *  - DDS topic name "rt" + the ROS topic name: rt/drc_state, rt/drc_control;
 *  - DDS type name "<package>::msg::dds_::<Message>_";
 *  - its own type support: keyless, XCDR1 the only data representation, and
 *    no XTypes type information, so that Cyclone matches by type name (the
 *    descriptors below are stripped of theirs, and restricted to XCDR1);
 *  - QoS rmw_qos_profile_default: reliable (max blocking infinite),
 *    volatile, keep-last 10, liveliness automatic, no autodispose.
 * The types come from this test's own compilation of
 * api/dds/ros2/drc_ros2.idl (the .msg files' IDL).
 *
 *   ros2_peer DOMAIN CONTROLLER_ID SEQ X1 [X2 ...]
 *
 * Checks that its writer and reader match drcd's, and what the matched
 * endpoints say (topic and type names exactly as ROS 2 expects, reliable,
 * volatile, XCDR1); that a reader under rosidl's plain type name
 * drc::msg::ControlAction matches nothing (names matter: no type
 * information to fall back on); publishes x as measurement SEQ of
 * CONTROLLER_ID (again every second until answered, as a node would) and
 * prints the answer as one JSON line: status, step, u, and the
 * encapsulation of the received sample (CDR_LE, XCDR1's, for a ROS 2 peer).
 * Exit 0 when all of that holds, 1 on a failed Cyclone call or check, 2 on
 * bad arguments. Every Cyclone return code is checked (dds_sleepfor has none). CYCLONEDDS_URI is
 * the configuration (the test pins it to loopback). */

#include <inttypes.h>
#include <stdbool.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <dds/dds.h>
#include <dds/ddsi/ddsi_serdata.h>

#include "drc_ros2.h"

#define ROS_TOPIC_PREFIX "rt"
#define ROS_DEFAULT_DEPTH 10
#define MAX_X 64

static int failed(const char *what, dds_return_t rc) {
  fprintf(stderr, "ros2_peer: %s: %s\n", what, dds_strretcode(rc));
  return 1;
}

static int check_failed(const char *what) {
  fprintf(stderr, "ros2_peer: check failed: %s\n", what);
  return 1;
}

/* rmw_cyclonedds's names: make_fqtopic and get_type_name_impl. */
static void ros_topic_name(char *out, size_t size, const char *ros_topic) {
  snprintf(out, size, "%s%s", ROS_TOPIC_PREFIX, ros_topic);
}
static void ros_type_name(char *out, size_t size, const char *package, const char *message) {
  snprintf(out, size, "%s::msg::dds_::%s_", package, message);
}

/* The descriptor as rmw_cyclonedds's sertype presents the type: keyless,
 * XCDR1 only, no type information, under `type_name`. */
static dds_topic_descriptor_t as_rmw_type(const dds_topic_descriptor_t *d, const char *type_name) {
  dds_topic_descriptor_t rmw = {
      .m_size = d->m_size,
      .m_align = d->m_align,
      .m_flagset = (d->m_flagset & ~(uint32_t)DDS_TOPIC_XTYPES_METADATA) | DDS_TOPIC_RESTRICT_DATA_REPRESENTATION,
      .m_nkeys = 0,
      .m_typename = type_name,
      .m_keys = NULL,
      .m_nops = d->m_nops,
      .m_ops = d->m_ops,
      .m_meta = d->m_meta,
      .type_information = {NULL, 0},
      .type_mapping = {NULL, 0},
      .restrict_data_representation = DDS_DATA_REPRESENTATION_FLAG_XCDR1};
  return rmw;
}

/* create_readwrite_qos with rmw_qos_profile_default. */
static dds_qos_t *ros_default_qos(void) {
  dds_qos_t *qos = dds_create_qos();
  dds_qset_writer_data_lifecycle(qos, false);
  dds_qset_history(qos, DDS_HISTORY_KEEP_LAST, ROS_DEFAULT_DEPTH);
  dds_qset_reliability(qos, DDS_RELIABILITY_RELIABLE, DDS_INFINITY);
  dds_qset_durability(qos, DDS_DURABILITY_VOLATILE);
  dds_qset_liveliness(qos, DDS_LIVELINESS_AUTOMATIC, DDS_INFINITY);
  return qos;
}

/* Whether `qos` (a matched endpoint's) is reliable, volatile and offers or
 * accepts XCDR1 (`only`: XCDR1 and nothing else). */
static int check_remote_qos(const dds_qos_t *qos, bool only, const char *what) {
  dds_reliability_kind_t reliability;
  dds_duration_t blocking;
  dds_durability_kind_t durability;
  uint32_t n = 0;
  dds_data_representation_id_t *ids = NULL;
  if (!dds_qget_reliability(qos, &reliability, &blocking) || reliability != DDS_RELIABILITY_RELIABLE) {
    return check_failed(what);
  }
  if (!dds_qget_durability(qos, &durability) || durability != DDS_DURABILITY_VOLATILE) return check_failed(what);
  if (!dds_qget_data_representation(qos, &n, &ids)) return check_failed(what);
  bool xcdr1 = false;
  for (uint32_t i = 0; i < n; i++) xcdr1 = xcdr1 || ids[i] == DDS_DATA_REPRESENTATION_XCDR1;
  const bool ok = xcdr1 && (!only || (n == 1 && ids[0] == DDS_DATA_REPRESENTATION_XCDR1));
  dds_free(ids);
  return ok ? 0 : check_failed(what);
}

/* Waits (at most 30 s) until `entity` (a writer if `writer`) has a match. */
static int wait_for_match(dds_entity_t entity, bool writer, const char *what) {
  for (int waited_ms = 0; waited_ms < 30000; waited_ms += 10) {
    uint32_t count = 0;
    if (writer) {
      dds_publication_matched_status_t status;
      const dds_return_t rc = dds_get_publication_matched_status(entity, &status);
      if (rc < 0) return failed("dds_get_publication_matched_status", rc);
      count = status.current_count;
    } else {
      dds_subscription_matched_status_t status;
      const dds_return_t rc = dds_get_subscription_matched_status(entity, &status);
      if (rc < 0) return failed("dds_get_subscription_matched_status", rc);
      count = status.current_count;
    }
    if (count > 0) return 0;
    dds_sleepfor(DDS_MSECS(10));
  }
  fprintf(stderr, "ros2_peer: %s: no match within 30 s\n", what);
  return 1;
}

/* The one matched endpoint of `entity` must have these names and a ROS 2
 * peer's QoS. */
static int check_matched(dds_entity_t entity, bool writer, const char *topic, const char *type) {
  dds_instance_handle_t handles[4];
  const dds_return_t n = writer ? dds_get_matched_subscriptions(entity, handles, 4)
                                : dds_get_matched_publications(entity, handles, 4);
  if (n < 0) return failed("dds_get_matched_subscriptions/publications", n);
  if (n != 1) return check_failed("exactly one matched endpoint (drcd's)");
  dds_builtintopic_endpoint_t *remote = writer ? dds_get_matched_subscription_data(entity, handles[0])
                                               : dds_get_matched_publication_data(entity, handles[0]);
  if (remote == NULL) return check_failed("dds_get_matched_*_data returned the endpoint");
  int rc = 0;
  fprintf(stderr, "ros2_peer: matched drcd's %s: topic %s, type %s\n", writer ? "reader" : "writer",
          remote->topic_name, remote->type_name);
  if (strcmp(remote->topic_name, topic) != 0) rc = check_failed("the matched endpoint's topic name");
  if (rc == 0 && strcmp(remote->type_name, type) != 0) rc = check_failed("the matched endpoint's type name");
  /* drcd's writer must offer XCDR1 alone: a ROS 2 reader accepts nothing else. */
  if (rc == 0) rc = check_remote_qos(remote->qos, !writer, writer ? "drcd's reader QoS" : "drcd's writer QoS");
  dds_builtintopic_free_endpoint(remote);
  return rc;
}

/* Takes the samples of `reader` as serialized data; returns 1 with the
 * answer to (id, seq) in `*answer` (the caller frees its contents), 0 if
 * none yet, -1 on failure. `*encapsulation` gets the answer's CDR header. */
static int take_answer(dds_entity_t reader, const char *id, uint64_t seq, drc_msg_dds__ControlAction_ *answer,
                       unsigned *encapsulation) {
  struct ddsi_serdata *data[8];
  dds_sample_info_t infos[8];
  const dds_return_t taken = dds_takecdr(reader, data, 8, infos, DDS_ANY_STATE);
  if (taken < 0) {
    (void)failed("dds_takecdr", taken);
    return -1;
  }
  int found = 0;
  for (int i = 0; i < taken; i++) {
    if (infos[i].valid_data && found == 0) {
      unsigned char header[4];
      ddsi_serdata_to_ser(data[i], 0, sizeof header, header);
      drc_msg_dds__ControlAction_ sample;
      memset(&sample, 0, sizeof sample);
      if (!ddsi_serdata_to_sample(data[i], &sample, NULL, NULL)) {
        fprintf(stderr, "ros2_peer: a ControlAction did not deserialize\n");
        found = -1;
      } else if (sample.controller_id != NULL && strcmp(sample.controller_id, id) == 0 && sample.seq == seq) {
        *answer = sample;
        *encapsulation = (unsigned)header[0] << 8 | header[1];
        found = 1;
      } else {
        dds_sample_free(&sample, &drc_msg_dds__ControlAction__desc, DDS_FREE_CONTENTS);
      }
    }
    ddsi_serdata_unref(data[i]);
  }
  return found;
}

/* A reader of rt/drc_control under rosidl's plain IDL name,
 * drc::msg::ControlAction (without rmw's dds_ mangling), in a participant of
 * its own (one participant holds one type per topic name): it must match no
 * writer, or Cyclone would not be comparing type names at all. */
static int check_plain_name_matches_nothing(dds_domainid_t domain, const char *control_topic) {
  const dds_topic_descriptor_t plain_desc = as_rmw_type(&drc_msg_dds__ControlAction__desc, "drc::msg::ControlAction");
  const dds_entity_t participant = dds_create_participant(domain, NULL, NULL);
  if (participant < 0) return failed("dds_create_participant", participant);
  dds_qos_t *qos = ros_default_qos();
  const dds_entity_t topic = dds_create_topic(participant, &plain_desc, control_topic, qos, NULL);
  const dds_entity_t reader = topic < 0 ? topic : dds_create_reader(participant, topic, qos, NULL);
  dds_delete_qos(qos);
  int rc = 0;
  if (topic < 0) {
    rc = failed("dds_create_topic (plain name)", topic);
  } else if (reader < 0) {
    rc = failed("dds_create_reader (plain name)", reader);
  } else {
    /* drcd's writer was discovered by the other participant already: 2 s
     * is ample for a match that would come. */
    dds_sleepfor(DDS_SECS(2));
    dds_subscription_matched_status_t status;
    const dds_return_t got = dds_get_subscription_matched_status(reader, &status);
    if (got < 0) rc = failed("dds_get_subscription_matched_status", got);
    else if (status.current_count != 0 || status.total_count != 0) rc = check_failed("drc::msg::ControlAction matched nothing");
    else fprintf(stderr, "ros2_peer: a reader typed drc::msg::ControlAction matched nothing, as it must\n");
  }
  const dds_return_t deleted = dds_delete(participant);
  if (deleted < 0 && rc == 0) rc = failed("dds_delete", deleted);
  return rc;
}

static int run(dds_entity_t participant, dds_domainid_t domain, const char *id, uint64_t seq, double *x, uint32_t n) {
  char state_topic[64], control_topic[64], state_type[96], control_type[96];
  ros_topic_name(state_topic, sizeof state_topic, "/drc_state");
  ros_topic_name(control_topic, sizeof control_topic, "/drc_control");
  ros_type_name(state_type, sizeof state_type, "drc", "StateMeasurement");
  ros_type_name(control_type, sizeof control_type, "drc", "ControlAction");
  const dds_topic_descriptor_t state_desc = as_rmw_type(&drc_msg_dds__StateMeasurement__desc, state_type);
  const dds_topic_descriptor_t control_desc = as_rmw_type(&drc_msg_dds__ControlAction__desc, control_type);

  dds_qos_t *qos = ros_default_qos();
  const dds_entity_t state = dds_create_topic(participant, &state_desc, state_topic, qos, NULL);
  const dds_entity_t control = dds_create_topic(participant, &control_desc, control_topic, qos, NULL);
  const dds_entity_t writer = state < 0 ? state : dds_create_writer(participant, state, qos, NULL);
  const dds_entity_t reader = control < 0 ? control : dds_create_reader(participant, control, qos, NULL);
  dds_delete_qos(qos);
  if (state < 0) return failed("dds_create_topic rt/drc_state", state);
  if (control < 0) return failed("dds_create_topic rt/drc_control", control);
  if (writer < 0) return failed("dds_create_writer", writer);
  if (reader < 0) return failed("dds_create_reader", reader);

  if (wait_for_match(writer, true, "rt/drc_state writer") != 0) return 1;
  if (wait_for_match(reader, false, "rt/drc_control reader") != 0) return 1;
  if (check_matched(writer, true, state_topic, state_type) != 0) return 1;
  if (check_matched(reader, false, control_topic, control_type) != 0) return 1;
  if (check_plain_name_matches_nothing(domain, control_topic) != 0) return 1;

  drc_msg_dds__StateMeasurement_ measurement;
  memset(&measurement, 0, sizeof measurement);
  measurement.controller_id = (char *)id;
  measurement.seq = seq;
  measurement.x._maximum = measurement.x._length = n;
  measurement.x._buffer = x;
  measurement.x._release = false;
  drc_msg_dds__ControlAction_ answer;
  unsigned encapsulation = 0;
  int found = 0;
  for (int waited_ms = 0; found == 0 && waited_ms < 30000; waited_ms += 10) {
    if (waited_ms % 1000 == 0) {
      const dds_return_t rc = dds_write(writer, &measurement);
      if (rc < 0) return failed("dds_write", rc);
    }
    found = take_answer(reader, id, seq, &answer, &encapsulation);
    if (found == 0) dds_sleepfor(DDS_MSECS(10));
  }
  if (found < 0) return 1;
  if (found == 0) return check_failed("an answer on rt/drc_control within 30 s");
  printf("{\"status\": \"%s\", \"step\": %" PRIu64 ", \"seq\": %" PRIu64 ", \"encapsulation\": \"0x%04x\", \"u\": [",
         answer.status == NULL ? "" : answer.status, answer.step, answer.seq, encapsulation);
  for (uint32_t i = 0; i < answer.u._length; i++) printf("%s%.17g", i == 0 ? "" : ", ", answer.u._buffer[i]);
  printf("]}\n");
  dds_sample_free(&answer, &drc_msg_dds__ControlAction__desc, DDS_FREE_CONTENTS);
  /* 0x0001: CDR_LE, XCDR1's encapsulation, which rmw_cyclonedds reads. */
  return encapsulation == 0x0001 ? 0 : check_failed("the answer is XCDR1 (encapsulation CDR_LE 0x0001)");
}

int main(int argc, char **argv) {
  if (argc < 5 || argc - 4 > MAX_X) {
    fprintf(stderr, "usage: ros2_peer DOMAIN CONTROLLER_ID SEQ X1 [X2 ...] (at most %d numbers)\n", MAX_X);
    return 2;
  }
  char *end = NULL;
  const unsigned long domain = strtoul(argv[1], &end, 10);
  if (*end != '\0' || domain > 230) return 2;
  const unsigned long long seq = strtoull(argv[3], &end, 10);
  if (*end != '\0') return 2;
  double x[MAX_X];
  const uint32_t n = (uint32_t)(argc - 4);
  for (uint32_t i = 0; i < n; i++) {
    x[i] = strtod(argv[4 + i], &end);
    if (*end != '\0') return 2;
  }
  const dds_entity_t participant = dds_create_participant((dds_domainid_t)domain, NULL, NULL);
  if (participant < 0) return failed("dds_create_participant", participant);
  const int rc = run(participant, (dds_domainid_t)domain, argv[2], (uint64_t)seq, x, n);
  const dds_return_t deleted = dds_delete(participant);
  if (deleted < 0) return failed("dds_delete", deleted);
  return rc;
}
