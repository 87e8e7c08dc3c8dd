"""docs/robustness.md from the robustness driver's saved results (``robustness.main``).

Pure text: every number and every verdict word comes from the flights the JSON holds, so
the same JSON gives the same report (``scripts/robustness.sh --render-only``).
"""

from __future__ import annotations

import statistics

from rlv_analysis.metrics import (
    MANEUVER_MARGIN_S,
    OSCILLATION_AFTER_SETTLING_S,
    OSCILLATION_CUTOFF_HZ,
    SETTLING_BAND_DEG,
    TRACKING_BOUND_DEG,
    TRACKING_START_S,
)

REFERENCE = 'reference_sinusoid'
DISTURBANCE_TITLES = {REFERENCE: 'the reference disturbance',
                      'band_limited_random': 'a band-limited random disturbance',
                      'step': 'a step disturbance'}
CHATTERING_LAW = 'bosmc'     # the paper's chattering comparison
UNLIMITED_NM = 1.0e8        # a limit above this is no limit (the plant's "none")
NOT_IDEAL = 'does not track even ideal'
NO_WINDOW = 'no steady window'
ENGINE_WORDS = {'graph': 'each through the whole graph: plant, guidance, controller, recorder',
                'direct': 'each in the direct engine, whose state digests are the graph\'s '
                          '(docs/design.md §11)'}
MARGIN_COLUMNS = ('largest measurement delay', 'lowest actuator bandwidth',
                  'largest noise, median (least–largest) over the seeds',
                  'lowest actuator effectiveness')


def number(value: float) -> str:
    """Three significant digits, powers of ten as 1.73e5."""
    text = f'{value:.3g}'
    if 'e' in text:
        mantissa, exponent = text.split('e')
        text = f'{mantissa}e{int(exponent)}'
    return text


def percent(resolution: float) -> str:
    """A search's resolution (a ratio, 1.1) as the step it resolves ('10 %')."""
    return f'{number(100.0 * (resolution - 1.0))} %'


def edge_text(value, unit: str = '') -> str:
    if value is None:
        return NOT_IDEAL
    if isinstance(value, str):
        return f'{value}{unit}'
    return f'{number(value)}{unit}'


def median_and_range(values: list) -> tuple:
    """(median, least, largest) of numbers or of edges where a text ('< x') is below all."""
    ordered = sorted(values, key=lambda v: float('-inf') if isinstance(v, str) else v)
    if all(not isinstance(v, str) for v in ordered):
        return statistics.median(ordered), ordered[0], ordered[-1]
    return ordered[(len(ordered) - 1) // 2], ordered[0], ordered[-1]    # the low median


def spread_text(values, unit: str = '') -> str:
    """One value, or the median with the least and largest: '5.96× (5.19–6.73)'."""
    if values is None:
        return NOT_IDEAL
    middle, least, largest = median_and_range(list(values))

    def shown(v):
        return v if isinstance(v, str) else number(v)
    if least == largest:
        return f'{shown(middle)}{unit}' + (' (every seed)' if len(values) > 1 else '')
    return f'{shown(middle)}{unit} ({shown(least)}–{shown(largest)})'


def limit_of(ideal: dict) -> float | None:
    """The smallest torque limit over axes, N m; None when the plant has none."""
    limits = [abs(v) for v in ideal.get('torque_limit_Nm') or [] if v is not None]
    return min(limits) if limits and min(limits) < UNLIMITED_NM else None


def ideal_text(ideal: dict) -> str:
    if not ideal['completed']:
        return f"does not track (stopped: {ideal['failure']})"
    error = ideal.get('max_error_after_8s_deg')
    shown = '—' if error is None else f'{number(float(f"{error:.2g}"))} deg'
    return f"{'tracks' if ideal['tracks'] else 'does not track'}, {shown}"


def margin_table(rows: list[dict]) -> list[str]:
    lines = ['| law (preset) | scenario | ideal sensors and actuator: verdict, max \\|e\\| '
             f'after {TRACKING_START_S:g} s | ' + ' | '.join(MARGIN_COLUMNS) + ' |',
             '|---|---|---|' + '---|' * len(MARGIN_COLUMNS)]
    for row in rows:
        noise = row['noise_factor']
        lines.append(f"| {row['subject']['label']} | `{row['subject']['scenario']}` | "
                     f"{ideal_text(row['ideal'])} | "
                     f"{edge_text(row['delay_steps'], ' steps')} | "
                     f"{edge_text(row['bandwidth_hz'], ' Hz')} | "
                     f"{spread_text(noise, '×')} | {edge_text(row['effectiveness'])} |")
    return lines


def largest_axis(pp_Nm) -> float | None:
    values = [v for v in pp_Nm or [] if v is not None]
    return max(values) if values else None


def level_values(flights: list[dict]) -> list[float]:
    return [v for v in (largest_axis(flight['pp_Nm']) for flight in flights) if v is not None]


def oscillation_cell(flights: list[dict]) -> str:
    values = level_values(flights)
    cell = spread_text(values) if values else NO_WINDOW
    failing = sum(not flight['tracks'] for flight in flights)
    if failing:
        cell += (' (does not track)' if len(flights) == 1
                 else f' ({failing} of {len(flights)} do not track)')
    return cell


def oscillation_table(rows: list[dict], levels: list[str]) -> list[str]:
    lines = ['| law (preset) | scenario | ' + ' | '.join(
        f'noise ×{float(level):g}' for level in levels) + ' |',
        '|---|---|' + '---|' * len(levels)]
    for row in rows:
        cells = ([oscillation_cell(row['by_level'][level]) for level in levels]
                 if row['by_level'] else [NOT_IDEAL] * len(levels))
        lines.append(f"| {row['subject']['label']} | `{row['subject']['scenario']}` | "
                     + ' | '.join(cells) + ' |')
    return lines


def axes_range(values: list[float]) -> str:
    least, largest = min(values), max(values)
    return (f'{number(least)} N m' if least == largest
            else f'{number(least)} to {number(largest)} N m')


def largest_magnitude(described: dict) -> float:
    return max(abs(v) for v in (*described['min_Nm'], *described['max_Nm']))


def disturbance_text(name: str, described: dict, reference: dict | None,
                     first_maneuver_s: float | None = None) -> str:
    """What one disturbance does over the run, from its sampled values."""
    parameters = described['parameters']
    start, end = described['start_Nm'], described['end_Nm']
    if name == REFERENCE:
        motion = 'only ramps' if described['only_rises'] else 'goes'
        return (f"The reference disturbance (amplitude "
                f"{number(parameters['disturbance_amplitude_Nm'])} N m) {motion} from "
                f"{axes_range(start)} to {axes_range(end)} over the run, "
                f"the same on every axis: a slow drift that any integral action follows.")
    scale = (f', {largest_magnitude(described) / largest_magnitude(reference):.2g}× the '
             f'reference\'s largest value' if reference and largest_magnitude(reference) else '')
    if name == 'band_limited_random':
        return (f"The band-limited random disturbance (zero mean, standard deviation "
                f"{number(parameters['disturbance_random_std_Nm'])} N m per axis, the reference's "
                f"amplitude; first-order corner {parameters['disturbance_random_bandwidth_hz']:g}"
                f" Hz; seed {parameters['disturbance_random_seed']}, independent axes) ranges "
                f"from {number(min(described['min_Nm']))} to "
                f"{number(max(described['max_Nm']))} N m over the run{scale}, "
                f"changing within seconds where the reference drifts.")
    if name == 'step':
        onset = parameters['disturbance_step_time_s']
        before = (f' and before the first maneuver ({first_maneuver_s:g} s)'
                  if first_maneuver_s and onset < first_maneuver_s else '')
        return (f"The step disturbance is zero until {onset:g} s, then "
                f"{axes_range(parameters['disturbance_constant_Nm'])} on every axis at "
                f"once{scale}, reached instantly; it comes after the {TRACKING_START_S:g} s "
                f"from which the verdict counts{before}, so its transient is judged.")
    return f"{name}: from {axes_range(start)} to {axes_range(end)}."


def render(saved: dict) -> str:
    """The whole report."""
    margins, oscillation = saved['margins'], saved['oscillation']
    seeds, bounds = saved['seeds'], saved['search_bounds']
    noise_base = saved['noise_base']
    attitude, rate = (noise_base['attitude_noise_std_deg'],
                      noise_base['body_rate_noise_std_degps'])
    minutes = saved['wall_s'] / 60.0
    step = percent(saved['resolution'])
    without = sorted({row['subject']['law'].upper() for row in margins
                      if not row['subject']['additions']})
    single = (f"; a law with none ({', '.join(without)}) is one law in both, flown once"
              if without else '')
    first_maneuver = next((row['ideal'].get('first_maneuver_s') for row in margins
                           if row['ideal'].get('first_maneuver_s')), None)
    scenarios = '; '.join(f'`{name}`: {text}' for name, text in saved['scenarios'].items())
    lines = [
        '# Robustness margins: non-ideal sensors and actuators, both presets', '',
        f"Made by `{saved['command']}` at commit {saved['commit']} on {saved['date']} "
        f"({len(saved['runs'])} runs of {saved['duration_s']:g} s in {minutes:.1f} min, "
        f"{ENGINE_WORDS[saved['engine']]}). One non-ideality at a time; everything else is "
        f"the row's scenario ({scenarios}; each row flies its own law on it). "
        f"\"Tracks\" is `scripts/sil.sh`'s verdict: |e| < {TRACKING_BOUND_DEG:g} deg after "
        f"{TRACKING_START_S:g} s on every channel.", '',
        "Each law with additions of the bench flies in both presets (docs/design.md §6): "
        "`paper`, every addition set to the value that gives the seed's law, and `bench`, the "
        f"law as shipped{single}. Sensor noise is a factor on {attitude:g} deg of attitude "
        f"and {rate:g} deg/s of body-rate noise, drawn with "
        f"`sensor_seed` 0 to {seeds - 1}: the noise edge and the oscillation are given as the "
        f"median (least–largest) over the {seeds} seeds.", '',
        f'Delay to the step; bandwidth, noise and effectiveness to {step} (the value shown '
        f'tracks; {step} beyond it does not, or the search bound was reached: '
        f"{bounds['delay_steps']} steps, {bounds['bandwidth_hz']:g} Hz, "
        f"{bounds['noise_factor']:g}×, {bounds['effectiveness']:g}).", '']
    for name in saved['disturbances']:
        rows = [row for row in margins if row['disturbance'] == name]
        lines += [f'## Margins under {DISTURBANCE_TITLES.get(name, name)}', '',
                  disturbance_text(name, saved['disturbances'][name],
                                   saved['disturbances'].get(REFERENCE), first_maneuver),
                  '',
                  *margin_table(rows), '']
    levels = sorted({level for row in oscillation if row['by_level']
                     for level in row['by_level']}, key=float)
    lines += ['## Steady-state torque oscillation against sensor noise', '',
              f'Peak to peak of the commanded torque less its content below '
              f'{OSCILLATION_CUTOFF_HZ:g} Hz, over the steady windows (from settling + '
              f'{OSCILLATION_AFTER_SETTLING_S:g} s to the first maneuver and between '
              f'maneuvers, {MANEUVER_MARGIN_S:g} s after each left out), the metric of every '
              'report (docs/design.md §7), on the axis where it is largest, N m, under the '
              'reference disturbance; median (least–largest) over the seeds. '
              f'"{NO_WINDOW}": some channel never settles inside ±{SETTLING_BAND_DEG:g} deg '
              'before the first maneuver, so there is no window to measure (the run may still '
              'track).', '',
              *oscillation_table(oscillation, levels), '',
              "## What it means for the paper's claims", '']
    for paragraph in meaning(saved):
        lines += [paragraph, '']
    return '\n'.join(lines)


def margin_sentence(row: dict, period_ms: float | None) -> str:
    subject = row['subject']
    if row['delay_steps'] is None:
        return (f"{subject['label']} does not track `{subject['scenario']}` even with ideal "
                f"sensors and actuators.")
    delay = row['delay_steps']
    delay_ms = f' ({delay * period_ms:g} ms)' if period_ms else ''
    return (f"{subject['label']} tracks `{subject['scenario']}` with up to {delay} steps"
            f"{delay_ms} of measurement delay, an actuator as slow as "
            f"{edge_text(row['bandwidth_hz'], ' Hz')}, "
            f"{spread_text(row['noise_factor'], '×')} the nominal noise and "
            f"{edge_text(row['effectiveness'])} of its torque.")


def limit_sentence(rows: list[dict]) -> tuple[str | None, set]:
    """A law that tracks without the limit and not with it, in every preset: the paper's
    Case 1c point; and the (law, scenario) pairs it speaks for."""
    sentences, covered = [], set()
    for law in dict.fromkeys(row['subject']['law'] for row in rows):
        by_scenario: dict[str, list[dict]] = {}
        for row in rows:
            if row['subject']['law'] == law:
                by_scenario.setdefault(row['subject']['scenario'], []).append(row)
        free = sorted(name for name, mine in by_scenario.items()
                      if all(row['ideal']['tracks'] and limit_of(row['ideal']) is None
                             for row in mine))
        clipped = sorted(name for name, mine in by_scenario.items()
                         if all(not row['ideal']['tracks'] and limit_of(row['ideal'])
                                is not None for row in mine))
        if free and clipped:
            sentences.append(
                f"{law.upper()} tracks {', '.join(f'`{s}`' for s in free)} (no limit) in "
                f"every preset but not {', '.join(f'`{s}`' for s in clipped)} even ideal: "
                f"the torque limit clips a law that does not know it (the paper's Case 1c "
                f"point), so its margins are those without the limit.")
            covered |= {(law, name) for name in clipped}
    return ' '.join(sentences) or None, covered


def beyond(then, now, resolution: float) -> bool:
    """Two edges further apart than the search resolves (a text edge: when they differ)."""
    if isinstance(then, str) or isinstance(now, str):
        return then != now
    return max(then, now) > resolution * min(then, now)


def shift_sentence(name: str, rows: list[dict], reference: list[dict],
                   resolution: float) -> str:
    """How a disturbance moves the noise edge (median) and the lowest effectiveness from the
    reference disturbance's, row by row, where it moves them beyond the resolution."""
    before = {(row['subject']['label'], row['subject']['scenario']): row for row in reference}
    moved = []
    for row in rows:
        other = before.get((row['subject']['label'], row['subject']['scenario']))
        if not other or row['effectiveness'] is None or other['effectiveness'] is None:
            continue
        changes = []
        for key, words, unit in (('noise_factor', 'noise', '×'),
                                 ('effectiveness', 'effectiveness', '')):
            then, now = other[key], row[key]
            if key == 'noise_factor':
                then, now = median_and_range(then)[0], median_and_range(now)[0]
            if beyond(then, now, resolution):
                changes.append(f'{words} {edge_text(then, unit)} → {edge_text(now, unit)}')
        if changes:
            moved.append(f"{row['subject']['label']} on `{row['subject']['scenario']}` "
                         + ', '.join(changes))
    title = DISTURBANCE_TITLES.get(name, name)
    within = f'by more than the search resolves ({percent(resolution)})'
    if not moved:
        return (f"Under {title} no noise edge (median) or lowest effectiveness moves from "
                f"the reference disturbance's {within}.")
    return (f"Against the reference disturbance's, {title} moves {within} the noise edge "
            f"(median) or the lowest effectiveness of: " + '; '.join(moved) + '.')


def swing_words(values: list[float], limit: float) -> str:
    """What the steady swing does against the band between -limit and +limit."""
    past = sum(v > 2.0 * limit for v in values)
    every = ' at every seed' if len(values) > 1 else ''
    if past == len(values):
        return f'wider than the band{every}: the steady command swings past the limit'
    if past:
        return (f'wider than the band at {past} of {len(values)} seeds, where the steady '
                f'command swings past the limit')
    return f'narrower than the band{every}'


def oscillation_sentence(row: dict, limit: float | None, levels: dict) -> str | None:
    """The steady swing without noise, at half and at the nominal noise, against the limit."""
    if not row['by_level']:
        return None
    by_value = {float(level): flights for level, flights in row['by_level'].items()}
    parts = []
    for words, level in levels.items():
        values = level_values(by_value.get(level, []))
        if not values:
            continue
        text = f'{words} {spread_text(values, " N m")}'
        if limit:
            middle = median_and_range(values)[0]
            text += (f', {number(100.0 * middle / (2.0 * limit))} % of the band, '
                     f'{swing_words(values, limit)}')
        parts.append(text)
    if not parts:
        return None
    band = (f'the band between −u_max and +u_max is {number(2.0 * limit)} N m' if limit
            else 'no torque limit')
    return (f"{row['subject']['label']} on `{row['subject']['scenario']}` ({band}), the steady "
            f"command's peak to peak: " + '; '.join(parts) + '.')


def chattering_sentence(rows: list[dict]) -> str | None:
    """The other rows' swing at the nominal noise against the chattering law's without."""
    def median_at(row, level):
        by_value = {float(key): flights for key, flights in (row['by_level'] or {}).items()}
        values = level_values(by_value.get(level, []))
        return median_and_range(values)[0] if values else None
    parts = []
    for baseline in (row for row in rows if row['subject']['law'] == CHATTERING_LAW):
        chatter = median_at(baseline, 0.0)
        if not chatter:
            continue
        compared = [f"{row['subject']['label']} {number(100.0 * median_at(row, 1.0) / chatter)} %"
                    for row in rows if row['subject']['law'] != CHATTERING_LAW
                    and row['subject']['scenario'] == baseline['subject']['scenario']
                    and median_at(row, 1.0)]
        if compared:
            parts.append(f"At the nominal noise the steady swing on "
                         f"`{baseline['subject']['scenario']}` is, as a share of "
                         f"{CHATTERING_LAW.upper()}'s without noise ({number(chatter)} N m, "
                         f"the paper's example of a chattering law): " + ', '.join(compared)
                         + '.')
    return ' '.join(parts) or None


def disturbance_sentence(name: str, rows: list[dict]) -> str:
    title = DISTURBANCE_TITLES.get(name, name)
    failing = [f"{row['subject']['label']} on `{row['subject']['scenario']}`" for row in rows
               if not row['ideal']['tracks']]
    tracking = [row['ideal']['max_error_after_8s_deg'] for row in rows
                if row['ideal']['tracks'] and row['ideal']['max_error_after_8s_deg'] is not None]
    text = f'Under {title}, with ideal sensors and actuators, '
    if tracking:
        text += (f"{len(tracking)} of {len(rows)} rows track (max |e| after "
                 f"{TRACKING_START_S:g} s {min(tracking):.2g} to {max(tracking):.2g} deg)")
    else:
        text += 'no row tracks'
    return text + (f"; {', '.join(failing)} {'does' if len(failing) == 1 else 'do'} not."
                   if failing and tracking else '.')


def meaning(saved: dict) -> list[str]:
    """The conclusions, each only as strong as the numbers behind it."""
    margins = saved['margins']
    reference = [row for row in margins if row['disturbance'] == REFERENCE]
    first = ['The paper shows its laws with an ideal measurement and an instant actuator; '
             'the tables put numbers on what that hides.']
    ruled, covered = limit_sentence(reference)
    for row in reference:
        if (row['subject']['law'], row['subject']['scenario']) in covered:
            continue
        period = row['ideal'].get('control_period_s')
        first.append(margin_sentence(row, period * 1000.0 if period else None))
    if ruled:
        first.append(ruled)
    paragraphs = [' '.join(first)]

    levels = {'without noise': 0.0, 'at half the nominal noise': 0.5,
              'at the nominal noise': 1.0}
    ideal_of = {(row['subject']['label'], row['subject']['scenario']): row['ideal']
                for row in reference}
    swings = []
    for row in saved['oscillation']:
        ideal = ideal_of.get((row['subject']['label'], row['subject']['scenario']), {})
        sentence = oscillation_sentence(row, limit_of(ideal) if ideal else None, levels)
        if sentence:
            swings.append(sentence)
    chattering = chattering_sentence(saved['oscillation'])
    if chattering:
        swings.append(chattering)
    if swings:
        paragraphs.append(
            "Smoothness against the sensors. The paper's smoothness claim is about an ideal "
            "measurement; the noise reaches the torque through the Levant differentiators and "
            "the switching terms, which act on the measured signals. " + ' '.join(swings))

    verdicts = []
    for name in saved['disturbances']:
        rows = [row for row in margins if row['disturbance'] == name]
        verdicts.append(disturbance_sentence(name, rows))
        if name != REFERENCE:
            verdicts.append(shift_sentence(name, rows, reference, saved['resolution']))
    ramp = saved['disturbances'].get(REFERENCE)
    if len(verdicts) > 1 and ramp:
        motion = 'only ramps' if ramp['only_rises'] else 'goes'
        paragraphs.append(
            f"Disturbances. Over the {saved['duration_s']:g} s of a run the reference "
            f"disturbance {motion} from {axes_range(ramp['start_Nm'])} to "
            f"{axes_range(ramp['end_Nm'])}, which says little about disturbance rejection; "
            f"the others, of the same order, test it. " + ' '.join(verdicts))
    paragraphs.append('The finite-time and saturation claims are about the ideal loop; the '
                      "margins above are the bench's measurement, not a claim of the paper.")
    return paragraphs
