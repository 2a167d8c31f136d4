import { describe, expect, it } from 'vitest';
import { importWarnings, importWarningText } from '../src/ui/upload.js';

describe('import warnings on the upload result', () => {
  const warning = 'the file holds 482 frame rows but declares Frames: 481; read the declared 481 (a known exporter off-by-one)';

  it('reads them from the take provenance', () => {
    expect(importWarnings({ provenance: { units: 'cm', import_warnings: [warning] } })).toEqual([warning]);
    expect(importWarnings({ provenance: { import_warnings: ['', 3, ' ', 'b'] } })).toEqual(['b']);
  });

  it('says nothing for a take without warnings', () => {
    for (const take of [undefined, null, {}, { provenance: {} }, { provenance: { import_warnings: 'x' } }, { provenance: { import_warnings: [] } }]) {
      expect(importWarnings(take)).toEqual([]);
      expect(importWarningText(take)).toBeNull();
    }
  });

  it('writes one line, counting several warnings', () => {
    expect(importWarningText({ provenance: { import_warnings: [warning] } })).toBe(`Imported with a warning: ${warning}`);
    expect(importWarningText({ provenance: { import_warnings: ['a', 'b'] } })).toBe('Imported with 2 warnings: a; b');
  });
});
