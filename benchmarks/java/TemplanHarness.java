// templan's harness for running the thesis' Chapter 5 experiment on the thesis author's
// Java implementation (github.com/leoRoss/PQTree, package contiguityTree, Apache-2.0).
//
// This file is templan's own code; benchmarks/bench_java.py compiles it together with a
// temporary copy of the author's sources (it sits in their package to read a tree back).
// It never changes their code; the one-line equality fix is applied by bench_java.py to
// a second temporary copy.
//
//   java -cp DIR contiguityTree.TemplanHarness experiment lazy|uniform RUNS SEED WARMUP TARGET DEMOS
//       one line "counts c1 c2 ...", one line "iterations I nanos T cpu C" (wall, thread CPU)
//   java -cp DIR contiguityTree.TemplanHarness dump lazy|uniform RUNS SEED TARGET DEMOS
//       per experiment: "demo a b c ..." per demo drawn, then "stop K MODEL" (Java's model)
//   java -cp DIR contiguityTree.TemplanHarness update REPEAT FILE...
//       per file (four demos): learn three, time absorbing the fourth into copies (after
//       200 untimed updates of the first file, for the JIT);
//       one line "update N NANOS CPU_NANOS MODEL" (the fastest of REPEAT copies)
//   java -cp DIR contiguityTree.TemplanHarness stale DEMOS
//       the groups of the model learned from DEMOS whose field `size` is not their number
//       of children: "groups G stale S", then "stale SIZE CHILDREN GROUP" for each
//
// TARGET holds the target model in templan's notation (<...> in order, {...} in order or
// reversed, [...] any order); DEMOS the demonstrations that define it, one a line. Demos are
// drawn from TARGET by this file's own samplers: "lazy" chooses uniformly among the valid next
// actions at every step (drawn group by group: an r-group runs forward with probability
// f(first) / (f(first) + f(last)), a u-group's children come one after the other with
// probability proportional to f, where f counts the actions that can start a node), "uniform"
// draws every arrangement of every group uniformly (uniform over plans). The Java target is
// learned from DEMOS by the author's code, and an experiment stops when
// learned.equals(target), as the thesis' harness did.
package contiguityTree;

import java.io.IOException;
import java.lang.management.ManagementFactory;
import java.lang.management.ThreadMXBean;
import java.lang.reflect.Field;
import java.nio.charset.StandardCharsets;
import java.nio.file.Files;
import java.nio.file.Paths;
import java.util.ArrayDeque;
import java.util.ArrayList;
import java.util.Arrays;
import java.util.Collection;
import java.util.List;
import java.util.Random;

public final class TemplanHarness {
    /** A node of the target: kind 'a' (action), 's', 'r' or 'u'. */
    static final class T {
        final char kind;
        final String name;
        final List<T> kids = new ArrayList<>();
        int f; // actions that can start this node

        T(char kind, String name) {
            this.kind = kind;
            this.name = name;
        }
    }

    /** Parse templan's notation, iteratively. */
    static T parse(String text) {
        ArrayDeque<T> stack = new ArrayDeque<>();
        T root = new T('s', null); // a holder
        stack.push(root);
        StringBuilder token = new StringBuilder();
        for (int i = 0; i <= text.length(); i++) {
            char c = i < text.length() ? text.charAt(i) : ' ';
            boolean bracket = "<>{}[]".indexOf(c) >= 0;
            if (Character.isWhitespace(c) || bracket) {
                if (token.length() > 0) {
                    stack.peek().kids.add(new T('a', token.toString()));
                    token.setLength(0);
                }
                if (c == '<' || c == '{' || c == '[') {
                    T node = new T(c == '<' ? 's' : c == '{' ? 'r' : 'u', null);
                    stack.peek().kids.add(node);
                    stack.push(node);
                } else if (bracket) {
                    stack.pop();
                }
            } else {
                token.append(c);
            }
        }
        T top = root.kids.get(0);
        // f in postorder
        List<T> order = new ArrayList<>();
        ArrayDeque<T> todo = new ArrayDeque<>();
        todo.push(top);
        while (!todo.isEmpty()) {
            T v = todo.pop();
            order.add(v);
            for (T k : v.kids) todo.push(k);
        }
        for (int i = order.size() - 1; i >= 0; i--) {
            T v = order.get(i);
            if (v.kind == 'a') v.f = 1;
            else if (v.kind == 's') v.f = v.kids.get(0).f;
            else if (v.kind == 'r') v.f = v.kids.get(0).f + v.kids.get(v.kids.size() - 1).f;
            else {
                int total = 0;
                for (T k : v.kids) total += k.f;
                v.f = total;
            }
        }
        return top;
    }

    /** One plan of `root`, lazy (uniform among valid next actions) or uniform over plans. */
    static List<Object> draw(T root, boolean lazy, Random rng) {
        List<Object> out = new ArrayList<>();
        ArrayDeque<T> stack = new ArrayDeque<>();
        stack.push(root);
        T[] buffer = new T[8];
        while (!stack.isEmpty()) {
            T v = stack.pop();
            int k = v.kids.size();
            if (v.kind == 'a') {
                out.add(v.name);
            } else if (v.kind == 's') {
                for (int i = k - 1; i >= 0; i--) stack.push(v.kids.get(i));
            } else if (v.kind == 'r') {
                int a = v.kids.get(0).f, b = v.kids.get(k - 1).f;
                boolean forward = lazy ? rng.nextInt(a + b) < a : rng.nextBoolean();
                for (int i = 0; i < k; i++) stack.push(v.kids.get(forward ? k - 1 - i : i));
            } else {
                if (buffer.length < k) buffer = new T[k];
                for (int i = 0; i < k; i++) buffer[i] = v.kids.get(i);
                if (lazy) { // sequential sampling without replacement, weights f
                    int total = v.f;
                    for (int i = 0; i < k; i++) {
                        int r = rng.nextInt(total), j = i;
                        while (r >= buffer[j].f) r -= buffer[j++].f;
                        T chosen = buffer[j];
                        buffer[j] = buffer[i];
                        buffer[i] = chosen;
                        total -= chosen.f;
                    }
                } else { // Fisher-Yates
                    for (int i = k - 1; i > 0; i--) {
                        int j = rng.nextInt(i + 1);
                        T x = buffer[i];
                        buffer[i] = buffer[j];
                        buffer[j] = x;
                    }
                }
                for (int i = k - 1; i >= 0; i--) stack.push(buffer[i]);
            }
        }
        return out;
    }

    static List<List<Object>> readDemos(String path) throws IOException {
        List<List<Object>> demos = new ArrayList<>();
        for (String line : Files.readAllLines(Paths.get(path), StandardCharsets.UTF_8)) {
            String body = line.trim();
            if (body.isEmpty() || body.startsWith("#")) continue;
            demos.add(new ArrayList<>(Arrays.asList((Object[]) body.split("\\s+"))));
        }
        return demos;
    }

    static PQTree learn(List<List<Object>> demos) {
        PQTree tree = new PQTree();
        for (List<Object> demo : demos) {
            if (!tree.absorbPermutation(new ArrayList<>(demo))) throw new IllegalStateException("demo refused");
        }
        return tree;
    }

    /** Demos drawn until learned.equals(target); the number drawn. */
    static int experiment(PQTree target, T root, boolean lazy, Random rng, List<List<Object>> log) {
        PQTree learned = new PQTree();
        int drawn = 0;
        while (true) {
            List<Object> demo = draw(root, lazy, rng);
            if (log != null) log.add(demo);
            if (!learned.absorbPermutation(demo)) throw new IllegalStateException("demo refused");
            drawn++;
            if (learned.equals(target)) return drawn;
            if (drawn > 1_000_000) throw new IllegalStateException("no end");
        }
    }

    // -- reading a tree back (for dumps): templan's notation -------------------------------
    static Field headField, objectField;

    static String notation(PQTree tree) throws ReflectiveOperationException {
        if (headField == null) {
            headField = PQTree.class.getDeclaredField("head");
            headField.setAccessible(true);
            objectField = LeafNode.class.getDeclaredField("object");
            objectField.setAccessible(true);
        }
        StringBuilder out = new StringBuilder();
        ArrayDeque<Object> stack = new ArrayDeque<>(); // nodes, and closing strings
        stack.push(headField.get(tree));
        while (!stack.isEmpty()) {
            Object x = stack.pop();
            if (x instanceof String) {
                out.append((String) x);
                continue;
            }
            if (out.length() > 0 && out.charAt(out.length() - 1) != '<'
                    && out.charAt(out.length() - 1) != '{' && out.charAt(out.length() - 1) != '[') {
                out.append(' ');
            }
            if (x instanceof LeafNode) {
                out.append(objectField.get(x));
                continue;
            }
            InnerNode node = (InnerNode) x;
            String open = node instanceof UnOrderedNode ? "[" : node.isReversible() ? "{" : "<";
            String close = node instanceof UnOrderedNode ? "]" : node.isReversible() ? "}" : ">";
            out.append(open);
            stack.push(close);
            List<Node> kids = new ArrayList<>(node.getSubTasksForEfficientTraversal());
            for (int i = kids.size() - 1; i >= 0; i--) stack.push(kids.get(i));
        }
        return out.toString();
    }

    public static void main(String[] args) throws Exception {
        String mode = args[0];
        if (mode.equals("experiment") || mode.equals("dump")) {
            boolean lazy = args[1].equals("lazy");
            int runs = Integer.parseInt(args[2]);
            long seed = Long.parseLong(args[3]);
            boolean dump = mode.equals("dump");
            int warmup = dump ? 0 : Integer.parseInt(args[4]);
            int at = dump ? 4 : 5;
            T root = parse(new String(Files.readAllBytes(Paths.get(args[at])), StandardCharsets.UTF_8));
            PQTree target = learn(readDemos(args[at + 1]));
            Random warm = new Random(seed ^ 0x5DEECE66DL);
            for (int i = 0; i < warmup; i++) experiment(target, root, lazy, warm, null);
            Random rng = new Random(seed);
            StringBuilder counts = new StringBuilder("counts");
            long iterations = 0;
            ThreadMXBean threads = ManagementFactory.getThreadMXBean();
            long c0 = threads.getCurrentThreadCpuTime();
            long t0 = System.nanoTime();
            for (int i = 0; i < runs; i++) {
                List<List<Object>> log = dump ? new ArrayList<>() : null;
                int k = experiment(target, root, lazy, rng, log);
                iterations += k;
                counts.append(' ').append(k);
                if (dump) {
                    StringBuilder text = new StringBuilder();
                    for (List<Object> demo : log) {
                        text.append("demo");
                        for (Object a : demo) text.append(' ').append(a);
                        text.append('\n');
                    }
                    // the model at the stop, rebuilt from the same demos
                    text.append("stop ").append(k).append(' ').append(notation(learn(log)));
                    System.out.println(text);
                }
            }
            long nanos = System.nanoTime() - t0;
            long cpu = threads.getCurrentThreadCpuTime() - c0;
            System.out.println(counts);
            System.out.println("iterations " + iterations + " nanos " + nanos + " cpu " + cpu);
        } else if (mode.equals("update")) {
            int repeat = Integer.parseInt(args[1]);
            List<List<Object>> first = readDemos(args[2]);
            PQTree warm = learn(first.subList(0, 3));
            for (int r = 0; r < 200; r++) warm.copy().absorbPermutation(new ArrayList<>(first.get(3)));
            for (int f = 2; f < args.length; f++) {
                List<List<Object>> demos = readDemos(args[f]);
                PQTree base = learn(demos.subList(0, 3));
                long best = Long.MAX_VALUE, bestCpu = Long.MAX_VALUE;
                PQTree after = null;
                ThreadMXBean threads = ManagementFactory.getThreadMXBean();
                for (int r = 0; r < repeat; r++) {
                    PQTree copy = base.copy();
                    List<Object> demo = new ArrayList<>(demos.get(3));
                    long c0 = threads.getCurrentThreadCpuTime();
                    long t0 = System.nanoTime();
                    boolean ok = copy.absorbPermutation(demo);
                    long t = System.nanoTime() - t0;
                    long c = threads.getCurrentThreadCpuTime() - c0;
                    if (!ok) throw new IllegalStateException("demo refused");
                    best = Math.min(best, t);
                    bestCpu = Math.min(bestCpu, c);
                    after = copy;
                }
                System.out.println(
                        "update " + demos.get(0).size() + " " + best + " " + bestCpu + " " + notation(after));
            }
        } else if (mode.equals("stale")) {
            PQTree tree = learn(readDemos(args[1]));
            if (headField == null) notation(tree); // (sets up the reflection)
            int groups = 0;
            List<String> stale = new ArrayList<>();
            ArrayDeque<Node> todo = new ArrayDeque<>();
            todo.push((Node) headField.get(tree));
            while (!todo.isEmpty()) {
                Node node = todo.pop();
                if (!(node instanceof InnerNode)) continue;
                groups++;
                Collection<Node> kids = ((InnerNode) node).getSubTasksForEfficientTraversal();
                if (node.getSize() != kids.size()) {
                    PQTree one = new PQTree();
                    headField.set(one, node);
                    stale.add(node.getSize() + " " + kids.size() + " " + notation(one));
                }
                for (Node kid : kids) todo.push(kid);
            }
            System.out.println("groups " + groups + " stale " + stale.size());
            for (String line : stale) System.out.println("stale " + line);
        } else {
            throw new IllegalArgumentException("mode: experiment, dump, update or stale");
        }
    }
}
