/* Text to ARKit blendshapes, one CSV row per frame, with liblipmotion.
 *
 *   cc text_to_blendshapes.c $(pkg-config --cflags --libs lipmotion) -o text_to_blendshapes
 *   ./text_to_blendshapes "Bin blue at F two now" > blendshapes.csv
 *
 * Uses the default speaker (LIPMOTION_SPEAKER, else the installed one) at 25 fps; a second
 * argument names another speaker folder. */
#include <stdio.h>
#include <stdlib.h>

#include <lipmotion/lipmotion.h>

static int failed(const char* call) {
  fprintf(stderr, "text_to_blendshapes: %s: %s\n", call, lipmotion_last_error());
  return 1;
}

int main(int argc, char** argv) {
  lipmotion_speaker* speaker = NULL;
  lipmotion_session* session = NULL;
  lipmotion_frame frame;
  int ready = 0, i, status = 1;

  if (argc < 2 || argc > 3) {
    fprintf(stderr, "usage: text_to_blendshapes TEXT [SPEAKER_FOLDER] > OUT.csv\n");
    return 2;
  }
  if (lipmotion_speaker_open(argc == 3 ? argv[2] : NULL, &speaker) != LIPMOTION_OK)
    return failed("lipmotion_speaker_open");
  if (lipmotion_session_open(speaker, NULL, &session) != LIPMOTION_OK) {
    status = failed("lipmotion_session_open");
    goto done;
  }
  /* All the text at once, then the end of the input: every frame is ready after it. */
  if (lipmotion_speak(session, argv[1]) != LIPMOTION_OK) {
    status = failed("lipmotion_speak");
    goto done;
  }
  if (lipmotion_finish(session) != LIPMOTION_OK) {
    status = failed("lipmotion_finish");
    goto done;
  }
  printf("frame,time,phone");
  for (i = 0; i < LIPMOTION_BLENDSHAPE_COUNT; ++i) printf(",%s", lipmotion_blendshape_name(i));
  printf("\n");
  for (;;) {
    if (lipmotion_pull_frame(session, &frame, &ready) != LIPMOTION_OK) {
      status = failed("lipmotion_pull_frame");
      goto done;
    }
    if (!ready) break;
    printf("%lld,%.3f,%s", (long long)frame.index, frame.time, frame.phone);
    for (i = 0; i < LIPMOTION_BLENDSHAPE_COUNT; ++i) printf(",%.4f", frame.blendshapes[i]);
    printf("\n");
  }
  status = fflush(stdout) == 0 ? 0 : 1;
done:
  lipmotion_session_close(session);
  lipmotion_speaker_close(speaker);
  return status;
}
