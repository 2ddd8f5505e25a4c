/* Live speech to face frames with liblipmotion: raw PCM (signed 16-bit little-endian, mono,
 * 16 kHz) on standard input, each frame printed as a CSV row as soon as it is determined.
 *
 *   cc pcm_to_frames.c $(pkg-config --cflags --libs lipmotion) -o pcm_to_frames
 *   arecord -q -f S16_LE -r 16000 -c 1 | ./pcm_to_frames
 *   ffmpeg -loglevel error -i clip.mpg -f s16le -ac 1 -ar 16000 - | ./pcm_to_frames > frames.csv
 *
 * Columns: frame, time (s), phone, Rhubarb mouth shape, JawOpen, MouthClose, then the speaker's
 * face parameters p0, p1 … */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <lipmotion/lipmotion.h>

enum { kRate = 16000, kChunk = 320 }; /* 20 ms at a time, as a microphone brings it */

static int jaw_open = -1, mouth_close = -1;

static void find_blendshapes(void) {
  int i;
  for (i = 0; i < LIPMOTION_BLENDSHAPE_COUNT; ++i) {
    const char* name = lipmotion_blendshape_name(i);
    if (strcmp(name, "JawOpen") == 0) jaw_open = i;
    if (strcmp(name, "MouthClose") == 0) mouth_close = i;
  }
}

/* Prints every frame that is ready; 0 on success. */
static int print_ready(lipmotion_session* session) {
  lipmotion_frame frame;
  int ready = 0, i;
  for (;;) {
    if (lipmotion_pull_frame(session, &frame, &ready) != LIPMOTION_OK) return 1;
    if (!ready) return 0;
    printf("%lld,%.3f,%s,%c,%.4f,%.4f", (long long)frame.index, frame.time, frame.phone, frame.mouth_shape,
           frame.blendshapes[jaw_open], frame.blendshapes[mouth_close]);
    for (i = 0; i < frame.parameter_count; ++i) printf(",%.5g", frame.parameters[i]);
    printf("\n");
    fflush(stdout);
  }
}

int main(int argc, char** argv) {
  lipmotion_speaker* speaker = NULL;
  lipmotion_session* session = NULL;
  unsigned char bytes[2 * kChunk];
  int16_t samples[kChunk];
  size_t got, i;
  int p, status = 1;

  if (argc > 2) {
    fprintf(stderr, "usage: pcm_to_frames [SPEAKER_FOLDER] < audio.s16le > frames.csv\n");
    return 2;
  }
  find_blendshapes();
  if (lipmotion_speaker_open(argc == 2 ? argv[1] : NULL, &speaker) != LIPMOTION_OK ||
      lipmotion_session_open(speaker, NULL, &session) != LIPMOTION_OK)
    goto failed;
  printf("frame,time,phone,shape,JawOpen,MouthClose");
  for (p = 0; p < lipmotion_speaker_parameter_count(speaker); ++p) printf(",p%d", p);
  printf("\n");
  while ((got = fread(bytes, 2, kChunk, stdin)) > 0) {
    for (i = 0; i < got; ++i) samples[i] = (int16_t)(bytes[2 * i] | bytes[2 * i + 1] << 8);
    if (lipmotion_push_pcm(session, samples, got, kRate) != LIPMOTION_OK || print_ready(session) != 0) goto failed;
  }
  if (ferror(stdin)) {
    fprintf(stderr, "pcm_to_frames: reading standard input failed\n");
    goto done;
  }
  if (lipmotion_finish(session) != LIPMOTION_OK || print_ready(session) != 0) goto failed;
  status = 0;
  goto done;
failed:
  fprintf(stderr, "pcm_to_frames: %s\n", lipmotion_last_error());
done:
  lipmotion_session_close(session);
  lipmotion_speaker_close(speaker);
  return status;
}
