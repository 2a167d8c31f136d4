/**
 * The reference video on the viewer page (issue 21): the first loaded take that has one is
 * played beside the 3D view and kept on that take's frame both ways, through the take's own
 * time offset and rate of the compare mode. Read-only here: the annotation page uploads and
 * nudges the sync.
 */
import { getTakeVideo } from '../api/video.js';
import { el, setChildren } from './dom.js';
import { describeError } from './errors.js';
import { CODEC_NAMES, VideoLink, hasFootage } from './annotate/video.js';
import { globalTime, timeOfFrame } from '../viewer/timing.js';

/** The take whose video plays: the first of `takes` (in the page's order) that has one. */
export function pickVideoTake(takes, videos) {
  const i = videos.findIndex((v) => v && v.url);
  return i < 0 ? null : { take: takes[i], video: videos[i] };
}

/** Global viewer time at which `actor` shows its frame `frame` (its offset and rate applied). */
export function viewerTimeOfTakeFrame(frame, actor) {
  return globalTime(timeOfFrame(frame, actor.fps), actor.timing ?? {});
}

/**
 * Looks up the videos of `takes` ({id, take, actor}) and, when one has a video, fills
 * `panel` and links it to `viewer`. Returns {take, video, link} or null; a failed lookup is
 * said in the panel and the viewer works without it.
 */
export async function mountViewerVideo(viewer, panel, takes) {
  let videos;
  try {
    videos = await Promise.all(takes.map((t) => getTakeVideo(t.id)));
  } catch (err) {
    panel.hidden = false;
    setChildren(panel, el('p', { class: 'muted', id: 'viewer-video-error', text: `The reference video could not be loaded: ${describeError(err)}` }));
    return null;
  }
  const chosen = pickVideoTake(takes, videos);
  if (!chosen) {
    panel.hidden = true;
    return null;
  }
  const { take, video } = chosen;
  const actor = take.actor;
  const player = el('video', { id: 'viewer-video-player', src: video.url, preload: 'auto', muted: true, playsinline: true, controls: true, 'aria-label': `Reference video of ${take.take.name || `take ${take.id}`}` });
  player.muted = true;
  const none = el('div', { class: 'video-nofootage', id: 'viewer-video-nofootage', hidden: true, text: 'No footage at this frame' });
  const others = videos.filter((v) => v && v.url).length - 1;
  setChildren(
    panel,
    el('div', { class: 'panel-head' }, el('h2', { text: 'Reference video' }), el('span', { class: 'muted', text: ` · ${take.take.name || `take ${take.id}`}` })),
    el('div', { class: 'video-frame' }, player, none),
    el('div', { class: 'muted video-meta', text: `${video.original_name || 'video'} · ${CODEC_NAMES[video.codec] ?? video.codec}${video.duration_s ? ` · ${video.duration_s.toFixed(1)} s` : ''}${others > 0 ? ` · ${others} more take${others === 1 ? '' : 's'} with video: open ${others === 1 ? 'it' : 'them'} alone to watch` : ''}` }),
  );
  panel.hidden = false;
  const link = new VideoLink(player, {
    fps: actor.fps,
    frameCount: actor.frames,
    sync: video,
    onScrub: (frame) => {
      viewer.pause();
      viewer.setTime(viewerTimeOfTakeFrame(frame, actor));
    },
    onPlay: () => viewer.play(),
    onPause: () => viewer.pause(),
  });
  const follow = () => {
    const frame = viewer.frameOf(actor);
    const rate = actor.timing?.rate > 0 ? actor.timing.rate : 1;
    const inside = link.followViewer(frame, viewer.playing, (viewer.speed ?? 1) * rate);
    none.hidden = inside && hasFootage(frame, actor.fps, video, player.duration);
  };
  viewer.on('frame', follow);
  viewer.on('state', follow);
  player.addEventListener('loadedmetadata', follow);
  follow();
  return { take, video, link };
}
