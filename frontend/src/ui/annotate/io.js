/**
 * Import / export of a take's annotations: the status lines, the download names, and the
 * export download itself (the server names the CSV "annotations.csv", and Content-Disposition
 * wins over an <a download> name, so the file is fetched and saved under ours).
 */
import { annotationEafUrl, annotationExportUrl, importAnnotations, importEaf } from '../../api/index.js';
import { el } from '../dom.js';

/** The status line after an import: how many were stored, and rows already there. */
export function importSummary(res, fileName) {
  const n = res?.imported ?? 0;
  const dup = Array.isArray(res?.duplicates) ? res.duplicates.length : 0;
  const again = dup ? ` ${dup} row${dup === 1 ? ' was' : 's were'} already stored and skipped.` : '';
  return `Imported ${n} annotation${n === 1 ? '' : 's'} from ${fileName}.${again}`;
}

/** Download file name for the annotation export of a take (csv, json or ELAN's eaf). */
export function exportFileName(take, format) {
  return `annotations-take-${take}.${['json', 'eaf'].includes(format) ? format : 'csv'}`;
}

/** Where a format's export comes from: ELAN's EAF is the take's own endpoint. */
export function exportUrl(takeId, format) {
  return format === 'eaf' ? annotationEafUrl(takeId) : annotationExportUrl(takeId, format);
}

/** Whether an import file is an ELAN document (imported into this take) rather than CSV/JSON. */
export function isEafFile(name) {
  return /\.eaf$/i.test(String(name ?? ''));
}

/** Imports a file the user picked: an .eaf into this take, CSV/JSON through the study import. */
export function importFile(takeId, file) {
  return isEafFile(file.name) ? importEaf(takeId, file) : importAnnotations(file);
}

/** A plain left click (not one that opens a tab or saves the link itself). */
export function isPlainClick(e) {
  return e.button === 0 && !e.ctrlKey && !e.metaKey && !e.shiftKey;
}

/** Fetches the export and saves it as exportFileName; resolves to that name. */
export async function downloadExport(takeId, format) {
  const name = exportFileName(takeId, format);
  const res = await fetch(exportUrl(takeId, format), { credentials: 'same-origin' });
  if (!res.ok) throw new Error(`HTTP ${res.status}`);
  const url = URL.createObjectURL(await res.blob());
  const a = el('a', { href: url, download: name, hidden: true });
  document.body.append(a);
  a.click();
  a.remove();
  setTimeout(() => URL.revokeObjectURL(url), 10000);
  return name;
}
