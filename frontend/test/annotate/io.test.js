import { describe, expect, it } from 'vitest';
import { exportFileName, exportUrl, isEafFile } from '../../src/ui/annotate/io.js';

describe('ELAN files on the import / export panel', () => {
  it('names and fetches the EAF export from the take’s own endpoint', () => {
    expect(exportFileName(7, 'eaf')).toBe('annotations-take-7.eaf');
    expect(exportFileName(7, 'csv')).toBe('annotations-take-7.csv');
    expect(exportUrl(7, 'eaf')).toBe('/api/takes/7/annotations/eaf/');
    expect(exportUrl(7, 'json')).toBe('/api/annotations/export/?take=7&format=json');
  });
  it('sends .eaf files (any case) to the EAF import and the rest to the study import', () => {
    expect(isEafFile('session 3.EAF')).toBe(true);
    expect(isEafFile('study.eaf')).toBe(true);
    expect(isEafFile('study.csv')).toBe(false);
    expect(isEafFile('eaf.json')).toBe(false);
    expect(isEafFile(undefined)).toBe(false);
  });
});
